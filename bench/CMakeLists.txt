# bench/<name>.bench.cpp -> wonder_bench_<name>. Names starting with radio_ link wonder::swarm,
# nn_ link wonder::nn, onboard_ link wonder::training (the on-board code, the simulator it is
# measured in, and the shapes of the trained networks). Each program runs its baseline in the
# same binary.
find_package(benchmark REQUIRED CONFIG)
file(GLOB bench_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.bench.cpp")
foreach(source IN LISTS bench_sources)
  get_filename_component(name "${source}" NAME)
  string(REPLACE ".bench.cpp" "" name "${name}")
  set(target wonder_bench_${name})
  add_executable(${target} "${source}")
  target_link_libraries(${target} PRIVATE wonder::wonder benchmark::benchmark_main
    wonder_project_settings)
  if(name MATCHES "^radio_")
    if(NOT TARGET wonder::swarm)
      continue()
    endif()
    target_link_libraries(${target} PRIVATE wonder::swarm)
  elseif(name MATCHES "^onboard_")
    if(NOT TARGET wonder::training)
      continue()
    endif()
    target_link_libraries(${target} PRIVATE wonder::training)
    # The rows on the shipped models read them from the source tree.
    target_compile_definitions(${target} PRIVATE WONDER_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
  elseif(name MATCHES "^nn_")
    target_link_libraries(${target} PRIVATE wonder::nn)
  endif()
  target_compile_definitions(${target} PRIVATE
    WONDER_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
endforeach()
