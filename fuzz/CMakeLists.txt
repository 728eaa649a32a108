# libFuzzer targets, one per parser and decoder (docs/robustness.md, "Fuzzing"). Built only with
# -DWONDER_BUILD_FUZZERS=ON and clang (libFuzzer is clang's), in a build folder of their own:
#   cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++-16 -DWONDER_BUILD_FUZZERS=ON \
#     -DWONDER_BUILD_TESTS=OFF -DWONDER_BUILD_EXAMPLES=OFF -DWONDER_BUILD_APPS=OFF
# scripts/fuzz.sh does this and runs them.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "WONDER_BUILD_FUZZERS needs clang (libFuzzer), e.g. "
    "-DCMAKE_CXX_COMPILER=clang++-16; this is ${CMAKE_CXX_COMPILER_ID}")
endif()

set(wonder_fuzz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
  -fno-omit-frame-pointer -g -O1)

# wonder_fuzzer(<name> LIBS ...): fuzz/<name>.fuzz.cpp into wonder_fuzz_<name>.
function(wonder_fuzzer name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  set(target wonder_fuzz_${name})
  add_executable(${target} ${name}.fuzz.cpp)
  target_compile_options(${target} PRIVATE ${wonder_fuzz_flags})
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${target} PRIVATE wonder::wonder ${ARG_LIBS} wonder_project_settings)
endfunction()

# The scene loaders and the simulator's trajectory codec need WONDER_WITH_SIMULATOR.
if(TARGET wonder::swarm)
  wonder_fuzzer(codec LIBS wonder::swarm)
  wonder_fuzzer(geojson LIBS wonder::physics)
  wonder_fuzzer(ply LIBS wonder::physics)
  wonder_fuzzer(obj LIBS wonder::physics)
  wonder_fuzzer(mitsuba LIBS wonder::physics)
endif()
find_package(yaml-cpp CONFIG REQUIRED)
wonder_fuzzer(dcop LIBS yaml-cpp)
target_include_directories(wonder_fuzz_dcop PRIVATE "${PROJECT_SOURCE_DIR}/examples/dcop")
if(TARGET wonder::nn)
  # On wonder::nn alone: the calls of harness::load_bundle without the simulator (model.fuzz.cpp).
  wonder_fuzzer(model LIBS wonder::nn)
  # Not a fuzzer: writes the model target's small seeds (fuzz/corpus/model/).
  add_executable(wonder_fuzz_model_seeds model_seeds.cpp)
  target_link_libraries(wonder_fuzz_model_seeds PRIVATE wonder::nn wonder_project_settings)
endif()
if(TARGET wonder::training)
  wonder_fuzzer(samples LIBS wonder::training)
  # Not a fuzzer: writes the samples target's small seeds (fuzz/corpus/samples/).
  add_executable(wonder_fuzz_sample_seeds sample_seeds.cpp)
  target_link_libraries(wonder_fuzz_sample_seeds PRIVATE wonder::training wonder_project_settings)
endif()
