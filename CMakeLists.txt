cmake_minimum_required(VERSION 3.16)
project(firn VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FIRN_OPENMP "Parallelise the solver with OpenMP" ON)
option(FIRN_MPI "Distribute runs over MPI ranks when MPI is found (a build without it runs one process)" ON)
option(FIRN_TESTS "Build the Catch2 test suite" ON)
option(FIRN_NATIVE "Tune for this CPU (-march=native); benchmarks only, never CI" OFF)

include(GNUInstallDirs)

# Everything the build produces lands under bin/ so that `firn` finds its
# plugins next to itself (bin/plugins) without installation.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(FIRN_PLUGIN_BUILD_DIR ${CMAKE_BINARY_DIR}/bin/plugins)
set(FIRN_PLUGIN_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/firn/plugins)
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Lua 5.4 EXACT REQUIRED)
find_package(VTK 9 REQUIRED COMPONENTS CommonCore CommonDataModel IOXML
             HINTS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/paraview-5.11/vtk)
find_package(CLI11 REQUIRED)
find_package(assimp REQUIRED)
if(FIRN_OPENMP)
  find_package(OpenMP REQUIRED)
endif()
set(FIRN_HAVE_MPI OFF)
if(FIRN_MPI)
  find_package(MPI COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    set(FIRN_HAVE_MPI ON)
    message(STATUS "Firn: MPI ${MPI_CXX_VERSION} found: distributed runs are built")
  else()
    message(STATUS "Firn: no MPI (libopenmpi-dev): this build runs one process")
  endif()
else()
  message(STATUS "Firn: FIRN_MPI=OFF: this build runs one process")
endif()

add_compile_options(-Wall -Wextra -Wpedantic)
# sqrt may then compile to one instruction: no branch to set errno for a negative argument.
add_compile_options(-fno-math-errno)
# No fused multiply-adds where a CPU has them (AVX-512's lane loops, -march=native): a * b + c
# rounded twice everywhere, so every version of the loops gives the same results (firn/lanes.hpp).
add_compile_options(-ffp-contract=off)
if(FIRN_NATIVE)
  add_compile_options(-march=native)
endif()

add_subdirectory(solver)
add_subdirectory(plugins)
add_subdirectory(app)

if(FIRN_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Installed package: headers, libfirn, plugins and a firnConfig.cmake so that
# out-of-tree plugins build with find_package(firn).
include(CMakePackageConfigHelpers)
install(DIRECTORY solver/include/firn DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT firnTargets NAMESPACE firn:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/firn)
configure_package_config_file(cmake/firnConfig.cmake.in ${CMAKE_BINARY_DIR}/firnConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/firn)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/firnConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/firnConfig.cmake ${CMAKE_BINARY_DIR}/firnConfigVersion.cmake
              cmake/FirnPlugin.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/firn)

# What a package holds beside the program, the library, the plugins, the scenes and the resources
# (app/, solver/, plugins/): the documentation, the scripts (plots, rendering, set-up) and the
# benchmarks. The program finds its scenes, resources and scripts beside itself (BIN/../share/firn),
# so an unpacked package runs from any root.
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY scripts/ DESTINATION ${CMAKE_INSTALL_DATADIR}/firn/scripts USE_SOURCE_PERMISSIONS)

# `cpack -G DEB` in the build folder: a Debian package installing to /usr (README, "Installing").
set(CPACK_PACKAGE_NAME firn)
set(CPACK_PACKAGE_VENDOR "Firn developers")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Discrete element simulation of snow and tools (bonded ice spheres)")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "Firn developers <firn@localhost>")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
# The run-time libraries of the Debian 12 packages it is built against (docs/toolchain: VTK is
# ParaView's).
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libc6, libstdc++6, libgomp1, liblua5.4-0, libassimp5, paraview")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "python3-matplotlib, python3-paraview, xvfb, ffmpeg")
include(CPack)
