# examples/dcop: a DCOP in pyDCOP YAML solved by repeated WONDER negotiations (needs yaml-cpp).
find_package(yaml-cpp CONFIG QUIET)
if(NOT TARGET yaml-cpp)
  message(STATUS "yaml-cpp not found: examples/dcop and its test are skipped")
  return()
endif()
add_executable(wonder_example_dcop main.cpp)
target_link_libraries(wonder_example_dcop PRIVATE wonder::wonder yaml-cpp CLI11::CLI11
  wonder_project_settings)
set_target_properties(wonder_example_dcop PROPERTIES OUTPUT_NAME dcop)

# tests/examples/dcop.test.cpp includes dcop_problem.hpp, so the examples test needs yaml-cpp
# too; tests/ is configured before examples/, so its target already exists here.
if(TARGET wonder_test_examples)
  target_link_libraries(wonder_test_examples PRIVATE yaml-cpp)
  target_compile_definitions(wonder_test_examples PRIVATE WONDER_HAVE_YAML_CPP=1)
endif()
