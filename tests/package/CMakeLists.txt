# Installs wonder into the build tree and builds a tiny consumer against the installed package,
# as a user would: find_package(wonder CONFIG REQUIRED COMPONENTS ...).
set(prefix "${CMAKE_CURRENT_BINARY_DIR}/prefix")
set(components "")
foreach(component draw physics swarm nn onboard harness training zmq)
  if(TARGET wonder::${component})
    list(APPEND components ${component})
  endif()
endforeach()
string(REPLACE ";" "," components_arg "${components}")
add_test(NAME package/find_package_consumer
  COMMAND "${CMAKE_COMMAND}"
    -DWONDER_BINARY_DIR=${PROJECT_BINARY_DIR}
    -DPREFIX=${prefix}
    -DCONSUMER_SOURCE=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DCONSUMER_BINARY=${CMAKE_CURRENT_BINARY_DIR}/consumer-build
    -DCOMPONENTS=${components_arg}
    -P "${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake")
set_tests_properties(package/find_package_consumer PROPERTIES TIMEOUT 600)
