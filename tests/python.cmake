# Reading a run in Python (docs/python.md): scripts/read_results.py on a short run of the default
# scene, and on one over 2 MPI ranks in an MPI build; its frames against the run's CSV and VTK's
# own reader, and docs/python.md's tested blocks: tests/scripts/python_check.sh. Debian's python3
# (python3-numpy, python3-pandas, python3-lz4 and python3-matplotlib; scripts/setup.sh).
find_program(FIRN_SYSTEM_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT FIRN_SYSTEM_PYTHON3)
  message(STATUS "no /usr/bin/python3: the Python reading test is left out")
  return()
endif()
set(FIRN_PYTHON_MPIEXEC "")
if(FIRN_HAVE_MPI AND MPIEXEC_EXECUTABLE)
  set(FIRN_PYTHON_MPIEXEC ${MPIEXEC_EXECUTABLE})
endif()
add_test(NAME python_read_results
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/python_check.sh $<TARGET_FILE:firn> ${FIRN_SYSTEM_PYTHON3}
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/python_read_results ${FIRN_PYTHON_MPIEXEC})
set_tests_properties(python_read_results PROPERTIES TIMEOUT 120 LABELS python PASS_REGULAR_EXPRESSION "(^|\n)ok: "
                     FAIL_REGULAR_EXPRESSION "FAIL" ENVIRONMENT "OMP_WAIT_POLICY=passive")
