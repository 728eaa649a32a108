cmake_minimum_required(VERSION 3.25)

# The version lives in include/wonder/version.hpp; read it so there is one place to bump.
file(READ "${CMAKE_CURRENT_SOURCE_DIR}/include/wonder/version.hpp" wonder_version_header)
foreach(part MAJOR MINOR PATCH)
  string(REGEX MATCH "#define WONDER_VERSION_${part} ([0-9]+)" _ "${wonder_version_header}")
  set(wonder_version_${part} "${CMAKE_MATCH_1}")
endforeach()

project(wonder
  VERSION ${wonder_version_MAJOR}.${wonder_version_MINOR}.${wonder_version_PATCH}
  DESCRIPTION "Header-only multi-agent trajectory negotiation (WONDER) with a radio simulator"
  LANGUAGES CXX)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(WONDER_BUILD_TESTS "Build the test suite" ${PROJECT_IS_TOP_LEVEL})
option(WONDER_BUILD_EXAMPLES "Build the example programs" ${PROJECT_IS_TOP_LEVEL})
option(WONDER_BUILD_BENCH "Build the Google Benchmark programs" OFF)
option(WONDER_BUILD_FUZZERS "Build the libFuzzer targets of fuzz/ (clang only; scripts/fuzz.sh)" OFF)
option(WONDER_BUILD_APPS "Build the wonder command-line program (needs wonder::swarm and wonder::draw)"
  ${PROJECT_IS_TOP_LEVEL})
option(WONDER_WITH_SIMULATOR
  "Provide the simulator components wonder::physics, wonder::swarm (Embree 3) and wonder::draw (libpng)"
  ON)
option(WONDER_WITH_NN "Provide wonder::nn (needs Eigen 3.4)" ON)
option(WONDER_WITH_ZMQ
  "Provide wonder::zmq, the ZeroMQ transport for agents in separate processes, when cppzmq is installed (docs/transports.md)"
  ON)
option(WONDER_WITH_MPI
  "Let the wonder program's sweeps run under mpirun when Open MPI is installed (docs/cluster.md)" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Every public header must compile on its own (STYLE §2.6). scripts/sanitize.sh turns the check
# off: it only compiles, the normal test build already does it, and under the sanitizers it costs
# a hundred more compilations.
option(WONDER_VERIFY_HEADERS "Check that every public header compiles on its own (with the tests)"
  ON)
if(WONDER_BUILD_TESTS AND WONDER_VERIFY_HEADERS)
  set(CMAKE_VERIFY_INTERFACE_HEADER_SETS ON)
endif()

# ---- wonder::wonder: the core, depends on nothing -------------------------------------------
file(GLOB wonder_core_headers CONFIGURE_DEPENDS
  "${PROJECT_SOURCE_DIR}/include/wonder/*.hpp"
  "${PROJECT_SOURCE_DIR}/include/wonder/core/*.hpp"
  "${PROJECT_SOURCE_DIR}/include/wonder/concepts/*.hpp"
  "${PROJECT_SOURCE_DIR}/include/wonder/negotiation/*.hpp"
  "${PROJECT_SOURCE_DIR}/include/wonder/reference/*.hpp"
  "${PROJECT_SOURCE_DIR}/include/wonder/diagnostics/*.hpp")
add_library(wonder INTERFACE)
add_library(wonder::wonder ALIAS wonder)
target_sources(wonder INTERFACE
  FILE_SET HEADERS BASE_DIRS "${PROJECT_SOURCE_DIR}/include" FILES ${wonder_core_headers})
target_compile_features(wonder INTERFACE cxx_std_20)
set(wonder_installed_targets wonder)
set(wonder_components "")

# ---- Optional components, each its own folder of include/wonder/ -----------------------------
# The layering rule (README "What is where", checked by tests/layering): a component includes
# the core and the components it DEPENDS on, nothing else.
include(cmake/WonderComponents.cmake)
set(wonder_component_table "")
if(WONDER_WITH_SIMULATOR)
  # Drawing: an RGB raster, a bitmap font and PNG output for the rollout pictures.
  wonder_component(draw LINKS PNG::PNG FIND PNG)
  # Propagation physics: scenes and their loaders, Embree ray tracing, the A2G field, A2A
  # links, the service metrics. Knows nothing of UAV behaviour.
  wonder_component(physics
    LINKS embree Threads::Threads nlohmann_json::nlohmann_json pugixml::pugixml
    FIND "embree 3" Threads "nlohmann_json 3" pugixml)
  # The swarm simulation and experiments on top of the physics: mobility, flocking, the
  # Environment of the simulator, observations, episodes, methods and baselines.
  wonder_component(swarm DEPENDS physics)
endif()
if(WONDER_WITH_NN)
  # Neural networks on Eigen: MLPs, losses, Adam, model files, the JEPA objective and the PPO
  # election actor. Knows nothing of the simulator.
  wonder_component(nn LINKS Eigen3::Eigen FIND "Eigen3 3.4")
endif()
if(WONDER_WITH_SIMULATOR AND WONDER_WITH_NN)
  # What runs on board a UAV: the static map, its view of the swarm, its deployment inputs, the
  # learned models, the link guard and the planner. Never the radio field or an evaluator.
  wonder_component(onboard DEPENDS swarm nn)
  # Where the on-board planners meet the simulator: views built from the simulator's state,
  # deployable methods in the episodes' method registry.
  wonder_component(harness DEPENDS onboard)
  # Training the on-board models from oracle labels of the simulator (alg:wonder_training).
  wonder_component(training DEPENDS harness)
endif()

if(WONDER_WITH_ZMQ)
  # The protocol's Transport over ZeroMQ sockets: one agent per process. Optional like MPI: ON
  # uses cppzmq when it is installed, and everything else builds without it.
  find_package(cppzmq CONFIG QUIET)
  if(cppzmq_FOUND)
    wonder_component(zmq LINKS cppzmq FIND "cppzmq CONFIG")
  else()
    message(STATUS "wonder: no cppzmq found; wonder::zmq (agents over sockets) is not built")
  endif()
endif()

# ---- Warnings for our own programs only, never for the exported targets ----------------------
add_library(wonder_project_settings INTERFACE)
target_compile_options(wonder_project_settings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
  -Wconversion -Wno-sign-conversion)

# ---- Install and package --------------------------------------------------------------------
install(TARGETS ${wonder_installed_targets} EXPORT wonderTargets
  FILE_SET HEADERS DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT wonderTargets NAMESPACE wonder:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/wonder)
configure_package_config_file(cmake/wonderConfig.cmake.in
  "${PROJECT_BINARY_DIR}/wonderConfig.cmake"
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/wonder)
# Header-only: any compiler may use it, so the version file is architecture independent.
write_basic_package_version_file("${PROJECT_BINARY_DIR}/wonderConfigVersion.cmake"
  COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES "${PROJECT_BINARY_DIR}/wonderConfig.cmake"
  "${PROJECT_BINARY_DIR}/wonderConfigVersion.cmake"
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/wonder)

if(WONDER_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(WONDER_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(WONDER_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(WONDER_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
if(WONDER_BUILD_APPS AND TARGET wonder::swarm AND TARGET wonder::draw AND EXISTS "${PROJECT_SOURCE_DIR}/apps/CMakeLists.txt")
  add_subdirectory(apps)
endif()
