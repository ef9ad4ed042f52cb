# Contact-law plugins: one folder each, built as modules into bin/plugins.
include(${PROJECT_SOURCE_DIR}/cmake/FirnPlugin.cmake)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${FIRN_PLUGIN_BUILD_DIR})
foreach(plugin hertz_mindlin linear_spring_dashpot parallel_bond)
  add_subdirectory(${plugin})
  install(TARGETS firn_${plugin} LIBRARY DESTINATION ${FIRN_PLUGIN_INSTALL_DIR})
endforeach()
