# Tests mirror include/wonder/: tests/<dir>/<header>.test.cpp. One executable per directory
# (fewer links on a 2-core machine); every case is discovered as its own ctest test.
find_package(doctest 2.4 REQUIRED CONFIG)
include("${doctest_DIR}/doctest.cmake")

add_library(wonder_test_main OBJECT main.cpp)
target_link_libraries(wonder_test_main PUBLIC doctest::doctest)

# wonder_test_suite(<dir> [LIBS ...] [ODR ...]): builds tests/<dir>/*.test.cpp into
# wonder_test_<dir>; ODR names translation units that include every header of a component and
# are linked in so that a header defining a non-inline function breaks the link (EnTT odr.cpp).
function(wonder_test_suite dir)
  cmake_parse_arguments(ARG "" "" "LIBS;ODR" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.test.cpp")
  if(NOT sources)
    return()
  endif()
  set(target wonder_test_${dir})
  add_executable(${target} ${sources} ${ARG_ODR} $<TARGET_OBJECTS:wonder_test_main>)
  target_include_directories(${target} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_link_libraries(${target} PRIVATE wonder::wonder ${ARG_LIBS} doctest::doctest
    wonder_project_settings)
  target_compile_definitions(${target} PRIVATE
    WONDER_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
    WONDER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # Every header must also compile alone; building the tests builds that check too.
  if(TARGET all_verify_interface_header_sets)
    add_dependencies(${target} all_verify_interface_header_sets)
  endif()
  doctest_discover_tests(${target} TEST_PREFIX "${dir}/" PROPERTIES TIMEOUT 300
    WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
endfunction()

# Compile-time checks: static_assert only, so building them is the test.
file(GLOB static_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/static/*.cpp")
if(static_sources)
  add_library(wonder_test_static OBJECT ${static_sources})
  target_link_libraries(wonder_test_static PRIVATE wonder::wonder wonder_project_settings)
endif()

foreach(dir core negotiation reference diagnostics)
  wonder_test_suite(${dir} ODR odr.cpp)
endforeach()
# tests/examples include the examples' model headers; the DCOP one needs yaml-cpp.
find_package(yaml-cpp CONFIG REQUIRED)
wonder_test_suite(examples LIBS yaml-cpp ODR odr.cpp)
if(TARGET wonder::radio)
  wonder_test_suite(radio LIBS wonder::radio ODR odr.cpp)
endif()
if(TARGET wonder::learn)
  wonder_test_suite(learn LIBS wonder::learn ODR odr.cpp learn/odr_learn.cpp)
endif()
if(TARGET wonder::learned)
  wonder_test_suite(learned LIBS wonder::learned ODR odr.cpp)
endif()

add_subdirectory(package)
