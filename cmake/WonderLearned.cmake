# wonder::learned: the learned methods on the radio simulator (deployment inputs, the JEPA world
# model as a WorldModel of RadioEnvironment, training data from the oracle). It links both
# optional components, so neither depends on the other.
file(GLOB_RECURSE wonder_learned_headers CONFIGURE_DEPENDS
  "${PROJECT_SOURCE_DIR}/include/wonder/learned/*.hpp")
add_library(wonder_learned INTERFACE)
add_library(wonder::learned ALIAS wonder_learned)
set_target_properties(wonder_learned PROPERTIES EXPORT_NAME learned)
if(wonder_learned_headers)
  target_sources(wonder_learned INTERFACE
    FILE_SET HEADERS BASE_DIRS "${PROJECT_SOURCE_DIR}/include" FILES ${wonder_learned_headers})
endif()
target_link_libraries(wonder_learned INTERFACE wonder_radio wonder_learn)
list(APPEND wonder_installed_targets wonder_learned)
list(APPEND wonder_components learned)
