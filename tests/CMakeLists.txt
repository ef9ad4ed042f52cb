find_package(Catch2 2 REQUIRED)
include(Catch)

file(GLOB FIRN_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(firn_tests ${FIRN_TEST_SOURCES})
target_link_libraries(firn_tests PRIVATE firn_scene Catch2::Catch2WithMain
                      VTK::CommonCore VTK::CommonDataModel VTK::IOXML)
if(FIRN_OPENMP)
  # test_parallel.cpp compares 1 and 2 threads: without OpenMP there it compares nothing.
  target_link_libraries(firn_tests PRIVATE OpenMP::OpenMP_CXX)
endif()
# test_chunk_queue.cpp tests a piece of the solver's own (not public) code.
target_include_directories(firn_tests PRIVATE ${PROJECT_SOURCE_DIR}/solver/src)
vtk_module_autoinit(TARGETS firn_tests MODULES VTK::CommonCore VTK::CommonDataModel VTK::IOXML)
target_compile_definitions(firn_tests PRIVATE
  FIRN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FIRN_TEST_PLUGIN_DIR="${FIRN_PLUGIN_BUILD_DIR}"
  FIRN_EXE="$<TARGET_FILE:firn>")
add_dependencies(firn_tests firn firn_hertz_mindlin firn_linear_spring_dashpot firn_parallel_bond)
# ctest -j runs test processes side by side on few cores: OpenMP threads that
# spin at barriers then starve each other, so they wait passively in tests.
catch_discover_tests(firn_tests WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
                     PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=passive")

# Further ctest entries (CLI, ParaView, out-of-tree plugin) are in cmake files beside this one.
file(GLOB FIRN_TEST_CMAKE CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(f ${FIRN_TEST_CMAKE})
  include(${f})
endforeach()
