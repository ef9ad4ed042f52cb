find_package(Catch2 2 REQUIRED)
include(Catch)

# Two test programs: the solver's tests link the solver alone (no Lua), the app's (the files
# that include a header of app/, directly or through scene_helpers.hpp) link the scene layer too.
file(GLOB FIRN_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
set(FIRN_SOLVER_TEST_SOURCES)
set(FIRN_SCENE_TEST_SOURCES)
foreach(source ${FIRN_TEST_SOURCES})
  file(STRINGS ${source} includes REGEX "^#include \"")
  set(uses_scene FALSE)
  foreach(line ${includes})
    string(REGEX REPLACE "^#include \"([^\"]+)\".*" "\\1" header "${line}")
    if(header STREQUAL "scene_helpers.hpp" OR EXISTS ${PROJECT_SOURCE_DIR}/app/${header})
      set(uses_scene TRUE)
    endif()
  endforeach()
  if(uses_scene)
    list(APPEND FIRN_SCENE_TEST_SOURCES ${source})
  else()
    list(APPEND FIRN_SOLVER_TEST_SOURCES ${source})
  endif()
endforeach()
add_executable(firn_tests ${FIRN_SOLVER_TEST_SOURCES})
target_link_libraries(firn_tests PRIVATE firn::solver)
add_executable(firn_scene_tests ${FIRN_SCENE_TEST_SOURCES})
target_link_libraries(firn_scene_tests PRIVATE firn_scene)
get_property(FIRN_PLUGIN_TARGETS GLOBAL PROPERTY FIRN_PLUGIN_TARGETS)
foreach(program firn_tests firn_scene_tests)
  target_link_libraries(${program} PRIVATE Catch2::Catch2WithMain VTK::CommonCore VTK::CommonDataModel VTK::IOXML)
  if(FIRN_OPENMP)
    # test_parallel.cpp compares 1 and 2 threads: without OpenMP there it compares nothing.
    target_link_libraries(${program} PRIVATE OpenMP::OpenMP_CXX)
  endif()
  # test_chunk_queue.cpp tests a piece of the solver's own (not public) code.
  target_include_directories(${program} PRIVATE ${PROJECT_SOURCE_DIR}/solver/src)
  vtk_module_autoinit(TARGETS ${program} MODULES VTK::CommonCore VTK::CommonDataModel VTK::IOXML)
  target_compile_definitions(${program} PRIVATE
    FIRN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    FIRN_TEST_PLUGIN_DIR="${FIRN_PLUGIN_BUILD_DIR}"
    FIRN_EXE="$<TARGET_FILE:firn>")
  add_dependencies(${program} firn ${FIRN_PLUGIN_TARGETS})
  # ctest -j runs test processes side by side on few cores: OpenMP threads that
  # spin at barriers then starve each other, so they wait passively in tests.
  catch_discover_tests(${program} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
                       PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=passive")
endforeach()

# Further ctest entries (CLI, ParaView, out-of-tree plugin) are in cmake files beside this one.
file(GLOB FIRN_TEST_CMAKE CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(f ${FIRN_TEST_CMAKE})
  include(${f})
endforeach()
