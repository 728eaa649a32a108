# wonder::radio: the RadioDynamics simulator (scenes, Embree ray tracing, radio field, metrics).
find_package(embree 3 REQUIRED CONFIG)
find_package(Threads REQUIRED)
# Scene loaders (scene_io.hpp): GeoJSON through nlohmann-json, Mitsuba XML through pugixml; the
# PNG writer (image.hpp) through libpng.
find_package(nlohmann_json 3 REQUIRED CONFIG)
find_package(pugixml REQUIRED CONFIG)
find_package(PNG REQUIRED)
file(GLOB_RECURSE wonder_radio_headers CONFIGURE_DEPENDS
  "${PROJECT_SOURCE_DIR}/include/wonder/radio/*.hpp")
add_library(wonder_radio INTERFACE)
add_library(wonder::radio ALIAS wonder_radio)
set_target_properties(wonder_radio PROPERTIES EXPORT_NAME radio)
if(wonder_radio_headers)
  target_sources(wonder_radio INTERFACE
    FILE_SET HEADERS BASE_DIRS "${PROJECT_SOURCE_DIR}/include" FILES ${wonder_radio_headers})
endif()
target_link_libraries(wonder_radio INTERFACE wonder embree Threads::Threads
  nlohmann_json::nlohmann_json pugixml::pugixml PNG::PNG)
# Extra find_dependency() lines the installed config needs for the radio component.
set(WONDER_RADIO_CONFIG_DEPENDENCIES
  "    find_dependency(nlohmann_json 3)\n    find_dependency(pugixml)\n    find_dependency(PNG)\n")
list(APPEND wonder_installed_targets wonder_radio)
list(APPEND wonder_components radio)
