# The library is header-only C++20, so it must build with the compilers its users have, not only
# with the GCC of the project's own build. With clang 16 (Debian's clang-16, installed by
# scripts/install-deps.sh): every public header compiles with -Wall -Wextra -Werror, and the
# SIMD clones of the radio field and the metrics (physics/a2g_field.hpp, physics/metrics.hpp)
# give the same bits as each other, as they do under GCC (config.hpp, WONDER_EXACT_FP_BEGIN).
find_program(WONDER_CLANGXX NAMES clang++-16 clang++)
if(NOT WONDER_CLANGXX)
  message(STATUS "wonder: no clang++ found, the portability tests are not registered")
  return()
endif()
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
get_target_property(wonder_eigen_includes Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
set(wonder_portability_args
  -DCLANGXX=${WONDER_CLANGXX} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
  -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR} "-DEIGEN_INCLUDE=${wonder_eigen_includes}")
add_test(NAME portability/clang_compiles_every_header
  COMMAND "${CMAKE_COMMAND}" ${wonder_portability_args} -DMODE=headers
    -P "${CMAKE_CURRENT_SOURCE_DIR}/clang.cmake")
add_test(NAME portability/clang_simd_clones_agree
  COMMAND "${CMAKE_COMMAND}" ${wonder_portability_args} -DMODE=clones
    -P "${CMAKE_CURRENT_SOURCE_DIR}/clang.cmake")
set_tests_properties(portability/clang_compiles_every_header portability/clang_simd_clones_agree
  PROPERTIES TIMEOUT 600 PASS_REGULAR_EXPRESSION "clang: (headers|clones) ok")
