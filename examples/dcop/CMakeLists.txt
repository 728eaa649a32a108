# examples/dcop: a DCOP in pyDCOP YAML solved by repeated WONDER negotiations (needs yaml-cpp).
find_package(yaml-cpp CONFIG REQUIRED)
add_executable(wonder_example_dcop main.cpp)
target_link_libraries(wonder_example_dcop PRIVATE wonder::wonder yaml-cpp CLI11::CLI11
  wonder_project_settings)
set_target_properties(wonder_example_dcop PROPERTIES OUTPUT_NAME dcop)
