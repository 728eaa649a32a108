# examples/embedding: the README's example of embedding the negotiation in your own planner.
add_executable(wonder_example_embedding main.cpp)
target_link_libraries(wonder_example_embedding PRIVATE wonder::wonder wonder_project_settings)
set_target_properties(wonder_example_embedding PROPERTIES OUTPUT_NAME embedding)
if(BUILD_TESTING OR WONDER_BUILD_TESTS)
  add_test(NAME examples/embedding COMMAND wonder_example_embedding)
endif()
