# examples/zmq_agent: one agent per process over ZeroMQ (needs wonder::zmq, i.e. cppzmq).
# tests/zmq starts ten of these and checks them against the in-memory negotiation.
if(NOT TARGET wonder::zmq)
  return()
endif()
add_executable(wonder_example_zmq_agent main.cpp)
target_link_libraries(wonder_example_zmq_agent PRIVATE wonder::zmq CLI11::CLI11
  wonder_project_settings)
set_target_properties(wonder_example_zmq_agent PROPERTIES OUTPUT_NAME zmq_agent)
if(BUILD_TESTING OR WONDER_BUILD_TESTS)
  # Bad input: a message naming the problem and a non-zero exit.
  add_test(NAME examples/zmq_agent/agent_outside_swarm
    COMMAND wonder_example_zmq_agent --agent 10 --agents 10 --endpoint ipc:///tmp/unused-)
  set_tests_properties(examples/zmq_agent/agent_outside_swarm PROPERTIES TIMEOUT 60
    PASS_REGULAR_EXPRESSION "--agent 10 is not in a swarm of 10 agents")
  add_test(NAME examples/zmq_agent/not_loopback
    COMMAND wonder_example_zmq_agent --agent 0 --endpoint tcp://10.0.0.1:5000)
  set_tests_properties(examples/zmq_agent/not_loopback PROPERTIES TIMEOUT 60
    PASS_REGULAR_EXPRESSION "binds only tcp://127.0.0.1:PORT or ipc://")
endif()
