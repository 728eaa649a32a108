# Application programs built on the library; apps/<name>/ each with its own CMakeLists.txt.
find_package(CLI11 2.1 REQUIRED CONFIG)
file(GLOB app_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*")
foreach(dir IN LISTS app_dirs)
  if(IS_DIRECTORY "${dir}" AND EXISTS "${dir}/CMakeLists.txt")
    add_subdirectory("${dir}")
  endif()
endforeach()
