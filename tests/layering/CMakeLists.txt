# The layering rule (README "What is where"): each folder of include/wonder/ includes only the
# folders it stands on. The first test checks the real tree; the second runs the same check on a
# tree whose physics header includes the swarm layer, and passes only if the check refuses it.
add_test(NAME layering/include_rule
  COMMAND "${CMAKE_COMMAND}" -DINCLUDE_DIR=${PROJECT_SOURCE_DIR}/include
    -P "${CMAKE_CURRENT_SOURCE_DIR}/check_layering.cmake")
add_test(NAME layering/refuses_physics_including_swarm
  COMMAND "${CMAKE_COMMAND}" -DINCLUDE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/violation/include
    -P "${CMAKE_CURRENT_SOURCE_DIR}/check_layering.cmake")
set_tests_properties(layering/refuses_physics_including_swarm PROPERTIES
  PASS_REGULAR_EXPRESSION "includes_swarm.hpp:3: includes <wonder/swarm/episode.hpp>, but physics/ may include only")
add_test(NAME layering/refuses_onboard_including_the_field
  COMMAND "${CMAKE_COMMAND}" -DINCLUDE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/violation/include
    -P "${CMAKE_CURRENT_SOURCE_DIR}/check_layering.cmake")
set_tests_properties(layering/refuses_onboard_including_the_field PROPERTIES
  PASS_REGULAR_EXPRESSION "peeks_at_field.hpp:3: includes <wonder/physics/a2g_field.hpp>, but onboard/ may include only.*peeks_at_field.hpp:4: includes <wonder/swarm/radio_environment.hpp>")
