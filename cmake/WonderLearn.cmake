# wonder::learn: JEPA radio world model, PPO election actor and their training (Eigen 3.4).
find_package(Eigen3 3.4 REQUIRED CONFIG)
file(GLOB_RECURSE wonder_learn_headers CONFIGURE_DEPENDS
  "${PROJECT_SOURCE_DIR}/include/wonder/learn/*.hpp")
add_library(wonder_learn INTERFACE)
add_library(wonder::learn ALIAS wonder_learn)
set_target_properties(wonder_learn PROPERTIES EXPORT_NAME learn)
if(wonder_learn_headers)
  target_sources(wonder_learn INTERFACE
    FILE_SET HEADERS BASE_DIRS "${PROJECT_SOURCE_DIR}/include" FILES ${wonder_learn_headers})
endif()
target_link_libraries(wonder_learn INTERFACE wonder Eigen3::Eigen)
list(APPEND wonder_installed_targets wonder_learn)
list(APPEND wonder_components learn)
