cmake_minimum_required(VERSION 3.25)
# cmake -DINCLUDE_DIR=<dir with wonder/> -P check_layering.cmake
#
# The layering rule of README "What is where": every header under include/wonder/<folder>/
# may include only the wonder folders its row below allows. A header that includes another
# folder's header fails the check, naming the file, the line and the rule it breaks. The rule
# is about #include lines only; what a header's code names follows from what it includes.
get_filename_component(INCLUDE_DIR "${INCLUDE_DIR}" ABSOLUTE)
if(NOT EXISTS "${INCLUDE_DIR}/wonder")
  message(FATAL_ERROR "check_layering: pass -DINCLUDE_DIR=<directory that holds wonder/>")
endif()

# The core library (wonder::wonder): these folders may include each other.
set(core_library top core concepts negotiation reference diagnostics)
# folder -> folders it may include ("top" = the headers directly in include/wonder/).
set(allowed_top top)
# wonder.hpp, the umbrella of the core library: never a component (STYLE §2.4).
set(allowed_umbrella ${core_library})
set(allowed_core top core)
set(allowed_concepts ${core_library})
set(allowed_negotiation ${core_library})
set(allowed_reference ${core_library})
set(allowed_diagnostics ${core_library})
set(allowed_draw top draw)
set(allowed_physics ${core_library} physics)
set(allowed_swarm ${core_library} physics swarm)
set(allowed_nn ${core_library} nn)
# onboard/ is the deployment boundary (SPEC §3): of the simulator it may include only the
# static knowledge a UAV carries (scene, ray tracer, A2A link model, metric weights, mobility),
# never the radio field (physics/a2g_field.hpp) or the evaluator (swarm/radio_environment.hpp).
# Entries naming a .hpp allow that one file.
set(allowed_onboard ${core_library} nn onboard physics/scene.hpp physics/embree_scene.hpp
  physics/a2a_link.hpp physics/metrics.hpp swarm/mobility.hpp)
set(allowed_harness ${core_library} physics swarm nn onboard harness)
set(allowed_training ${core_library} physics swarm nn onboard harness training)
set(allowed_zmq ${core_library} zmq)

file(GLOB_RECURSE headers RELATIVE "${INCLUDE_DIR}/wonder" "${INCLUDE_DIR}/wonder/*.hpp")
if(NOT headers)
  message(FATAL_ERROR "check_layering: no headers under ${INCLUDE_DIR}/wonder")
endif()
set(violations 0)
foreach(header IN LISTS headers)
  string(FIND "${header}" "/" slash)
  if(header STREQUAL "wonder.hpp")
    set(folder umbrella)
  elseif(slash EQUAL -1)
    set(folder top)
  else()
    string(SUBSTRING "${header}" 0 ${slash} folder)
  endif()
  if(NOT DEFINED allowed_${folder})
    message("${header}: folder '${folder}' has no layering rule; add a row to ${CMAKE_CURRENT_LIST_FILE}")
    math(EXPR violations "${violations} + 1")
    continue()
  endif()
  file(STRINGS "${INCLUDE_DIR}/wonder/${header}" lines)
  set(line_no 0)
  foreach(line IN LISTS lines)
    math(EXPR line_no "${line_no} + 1")
    if(NOT line MATCHES "^[ \t]*#[ \t]*include[ \t]*[<\"]wonder/([^>\"]+)[>\"]")
      continue()
    endif()
    set(target "${CMAKE_MATCH_1}")
    string(FIND "${target}" "/" target_slash)
    if(target_slash EQUAL -1)
      set(target_folder top)
    else()
      string(SUBSTRING "${target}" 0 ${target_slash} target_folder)
    endif()
    if(NOT target_folder IN_LIST allowed_${folder} AND NOT target IN_LIST allowed_${folder})
      string(REPLACE ";" ", " rule "${allowed_${folder}}")
      # Plain message(): one unwrapped line per violation, so tools and tests can match it.
      message("${header}:${line_no}: includes <wonder/${target}>, but ${folder}/ may include only: ${rule}")
      math(EXPR violations "${violations} + 1")
    endif()
  endforeach()
endforeach()
list(LENGTH headers count)
if(violations GREATER 0)
  message(FATAL_ERROR "layering: ${violations} violation(s) in ${count} headers")
endif()
message(STATUS "layering: ${count} headers follow the rule")
