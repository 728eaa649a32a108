# examples/payload: the closed-form payload table of the paper's Appendix A (tab:comm).
add_executable(wonder_example_payload main.cpp)
target_link_libraries(wonder_example_payload PRIVATE wonder::wonder CLI11::CLI11
  wonder_project_settings)
set_target_properties(wonder_example_payload PROPERTIES OUTPUT_NAME payload)
