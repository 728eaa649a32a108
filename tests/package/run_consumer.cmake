# cmake -P script: install, configure the consumer, build it, run it. Any failure is fatal.
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "command failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
endfunction()
file(REMOVE_RECURSE "${PREFIX}" "${CONSUMER_BINARY}")
run("${CMAKE_COMMAND}" --install "${WONDER_BINARY_DIR}" --prefix "${PREFIX}")
string(REPLACE "," ";" components "${COMPONENTS}")
run("${CMAKE_COMMAND}" -S "${CONSUMER_SOURCE}" -B "${CONSUMER_BINARY}"
  "-DCMAKE_PREFIX_PATH=${PREFIX}" "-DWONDER_COMPONENTS=${COMPONENTS}")
run("${CMAKE_COMMAND}" --build "${CONSUMER_BINARY}")
run("${CONSUMER_BINARY}/consumer")
