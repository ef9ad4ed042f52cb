# Firn's recursive coordinate bisection against Zoltan's partitioners on the same point sets
# (tests/partition/partition_compare.cpp; docs/benchmarks.md, "Partitioners: Firn's bisection
# against Zoltan"). Optional: only where MPI and Zoltan (Debian's libtrilinos-zoltan-dev, which
# setup.sh does not install) are found; without them this file adds nothing.
if(NOT FIRN_HAVE_MPI)
  return()
endif()
find_package(Zoltan CONFIG QUIET)
if(NOT Zoltan_FOUND)
  return()
endif()
# The library itself, not Debian's imported target trilinos_zoltan: that target's link interface
# names the Scotch development links (libptscotch.so, from libptscotch-dev), which the package does
# not depend on; the shared library records its own run-time dependencies.
find_library(FIRN_ZOLTAN_LIBRARY NAMES ${Zoltan_LIBRARIES} zoltan HINTS ${Zoltan_LIBRARY_DIRS})
if(NOT FIRN_ZOLTAN_LIBRARY)
  message(STATUS "Firn: Zoltan's configuration found but not its library: no firn_partition_compare")
  return()
endif()
message(STATUS "Firn: Zoltan found (${Zoltan_DIR}): firn_partition_compare is built")

# Compiles Firn's partition.cpp itself (it needs only Eigen and Firn's headers), not the solver.
add_executable(firn_partition_compare ${CMAKE_CURRENT_SOURCE_DIR}/partition/partition_compare.cpp
                                      ${PROJECT_SOURCE_DIR}/solver/src/parallel/partition.cpp)
target_include_directories(firn_partition_compare PRIVATE ${PROJECT_SOURCE_DIR}/solver/include
                                                          ${PROJECT_SOURCE_DIR}/solver/src)
target_include_directories(firn_partition_compare SYSTEM PRIVATE ${Zoltan_INCLUDE_DIRS})
target_link_libraries(firn_partition_compare PRIVATE ${FIRN_ZOLTAN_LIBRARY} MPI::MPI_CXX Eigen3::Eigen)
target_compile_options(firn_partition_compare PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-psabi>)  # as firn_solver
target_compile_definitions(firn_partition_compare PRIVATE
  FIRN_PARTITION_COMPARE_SOURCE="${CMAKE_CURRENT_SOURCE_DIR}/partition/partition_compare.cpp"
  FIRN_PARTITION_SOURCE_DIR="${PROJECT_SOURCE_DIR}/solver/src/parallel")

# A few seconds: Firn's cuts balance the slab and the heap to 1 % at 2 to 16 parts, the same
# assignment on every call, every point in its part's region and owner(x) its part.
add_test(NAME partition_firn_balance COMMAND firn_partition_compare --check)
set_tests_properties(partition_firn_balance PROPERTIES LABELS mpi TIMEOUT 300
                     ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
