# Contact- and bond-law plugins: every folder here with a CMakeLists.txt is one, built as a module
# into bin/plugins, so a new in-tree plugin is one folder and no list to edit. A folder whose
# CMakeLists.txt declares a project() of its own (example_out_of_tree) is built against an
# installed Firn instead, by its test (tests/out_of_tree.cmake).
include(${PROJECT_SOURCE_DIR}/cmake/FirnPlugin.cmake)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${FIRN_PLUGIN_BUILD_DIR})
file(GLOB plugin_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
set(plugin_targets)
foreach(dir ${plugin_dirs})
  if(NOT IS_DIRECTORY ${dir} OR NOT EXISTS ${dir}/CMakeLists.txt)
    continue()
  endif()
  file(STRINGS ${dir}/CMakeLists.txt own_project REGEX "^[ \t]*project[ \t]*\\(")
  if(own_project)
    continue()
  endif()
  get_filename_component(plugin ${dir} NAME)
  add_subdirectory(${plugin})
  install(TARGETS firn_${plugin} LIBRARY DESTINATION ${FIRN_PLUGIN_INSTALL_DIR})
  list(APPEND plugin_targets firn_${plugin})
endforeach()
# What the tests and the program depend on (tests/CMakeLists.txt).
set_property(GLOBAL PROPERTY FIRN_PLUGIN_TARGETS ${plugin_targets})
