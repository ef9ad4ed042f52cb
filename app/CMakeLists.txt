# The scene layer (Lua 5.4 bindings, run loop) as a library the tests link too,
# and the `firn` command line program on top of it.
file(GLOB FIRN_SCENE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scene/*.cpp)
add_library(firn_scene STATIC ${FIRN_SCENE_SOURCES} run_record.cpp run_folder.cpp)
target_include_directories(firn_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${LUA_INCLUDE_DIR})
target_link_libraries(firn_scene PUBLIC firn::solver ${LUA_LIBRARIES})
# Where the scene layer finds resources/snow.lua (firn.snow): FIRN_RESOURCE_DIR, then the
# source tree, then the installed copy.
# Where `require "lib.NAME"` looks after the scene's own folder: the source tree's scenes/,
# then the installed copy.
target_compile_definitions(firn_scene PRIVATE
  FIRN_RESOURCE_DIRS="${PROJECT_SOURCE_DIR}/resources:${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DATADIR}/firn/resources"
  FIRN_SCENE_DIRS="${PROJECT_SOURCE_DIR}/scenes:${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DATADIR}/firn/scenes")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/resources/ DESTINATION ${CMAKE_INSTALL_DATADIR}/firn/resources)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scenes/ DESTINATION ${CMAKE_INSTALL_DATADIR}/firn/scenes)

# A run's record (scene/run_record.cpp, run.json): JSON, the commit and the build options.
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(firn_scene PRIVATE nlohmann_json::nlohmann_json)
set(FIRN_COMMIT_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/firn_commit.hpp)
add_custom_target(firn_commit BYPRODUCTS ${FIRN_COMMIT_HEADER}
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${FIRN_COMMIT_HEADER}
          -P ${PROJECT_SOURCE_DIR}/cmake/firn_commit.cmake)
add_dependencies(firn_scene firn_commit)
target_include_directories(firn_scene PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_compile_definitions(firn_scene PRIVATE FIRN_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
  FIRN_BUILD_OPTIONS="FIRN_OPENMP=${FIRN_OPENMP} FIRN_NATIVE=${FIRN_NATIVE} FIRN_MPI=${FIRN_HAVE_MPI}")

add_executable(firn main.cpp sweep.cpp child_runs.cpp calibrate.cpp ranks.cpp report.cpp scripts_dir.cpp)
target_link_libraries(firn PRIVATE firn_scene CLI11::CLI11)
# Where `firn calibrate` and `firn report` find scripts/plot_calibrate.py and scripts/report.py
# (scripts_dir.cpp; FIRN_SCRIPT_DIR overrides it).
target_compile_definitions(firn PRIVATE FIRN_SCRIPT_DIR="${PROJECT_SOURCE_DIR}/scripts")
set_target_properties(firn PROPERTIES BUILD_RPATH "${CMAKE_BINARY_DIR}/lib")
install(TARGETS firn RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The man page, generated from the help (scripts/man_page.sh, help2man): firn.1 in the build tree.
find_program(FIRN_HELP2MAN help2man)
if(FIRN_HELP2MAN)
  set(FIRN_MAN_PAGE ${CMAKE_BINARY_DIR}/firn.1 CACHE INTERNAL "firn's man page")
  add_custom_command(OUTPUT ${FIRN_MAN_PAGE}
                     COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/man_page.sh ${FIRN_HELP2MAN} $<TARGET_FILE:firn> ${FIRN_MAN_PAGE}
                     DEPENDS firn ${PROJECT_SOURCE_DIR}/scripts/man_page.sh VERBATIM)
  add_custom_target(firn_man_page ALL DEPENDS ${FIRN_MAN_PAGE})
  install(FILES ${FIRN_MAN_PAGE} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
else()
  message(STATUS "Firn: no help2man, no man page (apt-get install help2man)")
endif()

# Kernel benchmarks (docs/benchmarks.md); measures, never asserts.
add_executable(firn-bench bench/bench_main.cpp bench/pour.cpp bench/sizes.cpp)
target_include_directories(firn-bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(firn-bench PRIVATE firn::solver CLI11::CLI11)
if(FIRN_OPENMP)
  target_link_libraries(firn-bench PRIVATE OpenMP::OpenMP_CXX)
endif()
