# The solver core: libfirn_solver.so. No Lua, no command line.
file(GLOB_RECURSE FIRN_SOLVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(firn_solver SHARED ${FIRN_SOLVER_SOURCES})
add_library(firn::solver ALIAS firn_solver)
set_target_properties(firn_solver PROPERTIES EXPORT_NAME solver VERSION ${PROJECT_VERSION})
target_include_directories(firn_solver PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(firn_solver PUBLIC cxx_std_20)
# The contact lanes (firn/lanes.hpp) are 32-byte vectors that never cross a call, so GCC's note
# that their ABI depends on AVX is noise for every user of the headers, plugins included.
target_compile_options(firn_solver PUBLIC $<$<CXX_COMPILER_ID:GNU>:-Wno-psabi>)
target_link_libraries(firn_solver PUBLIC Eigen3::Eigen PRIVATE ${CMAKE_DL_LIBS}
                      VTK::CommonCore VTK::CommonDataModel VTK::IOXML assimp::assimp)
if(FIRN_HAVE_MPI)
  target_link_libraries(firn_solver PRIVATE MPI::MPI_CXX)
  target_compile_definitions(firn_solver PRIVATE FIRN_WITH_MPI=1)
endif()
if(FIRN_OPENMP)
  target_link_libraries(firn_solver PRIVATE OpenMP::OpenMP_CXX)
  target_compile_definitions(firn_solver PRIVATE FIRN_WITH_OPENMP=1)
endif()
target_compile_definitions(firn_solver PRIVATE
  FIRN_VERSION="${PROJECT_VERSION}"
  FIRN_INSTALL_PLUGIN_DIR="${CMAKE_INSTALL_PREFIX}/${FIRN_PLUGIN_INSTALL_DIR}")
vtk_module_autoinit(TARGETS firn_solver MODULES VTK::CommonCore VTK::CommonDataModel VTK::IOXML)
install(TARGETS firn_solver EXPORT firnTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
