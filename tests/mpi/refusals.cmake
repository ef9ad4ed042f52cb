# What a distributed run refuses, with its message and status, and without hanging; and
# firn.rank() / firn.ranks() (tests/scenes/ranks.lua).
set(ENV{OMPI_ALLOW_RUN_AS_ROOT} 1)
set(ENV{OMPI_ALLOW_RUN_AS_ROOT_CONFIRM} 1)
set(ENV{OMP_WAIT_POLICY} passive)
function(expect name status pattern)
  execute_process(COMMAND ${MPIEXEC} --oversubscribe -np 2 ${ARGN}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 200)
  if(NOT rc STREQUAL "${status}" OR NOT "${out}${err}" MATCHES "${pattern}")
    message(FATAL_ERROR "FAIL: ${name}: exit ${rc} (expected ${status}), output:\n${out}\n${err}")
  endif()
  message(STATUS "${name}: exit ${rc}: ${err}")
endfunction()
expect("check under mpirun" 2 "only `firn run` is split over MPI ranks" ${FIRN} check ${SCENES}/default.lua)
expect("resume under mpirun" 2 "a run over MPI ranks writes no checkpoint yet"
       ${FIRN} run ${SCENES}/default.lua --out ${WORK}/resume --resume ${WORK}/resume)
# Built-in insertion: the solver refuses on every rank; the job ends with status 1.
expect("built-in insertion" 1 "built-in insertion \\(sieve\\) is not distributed over MPI ranks yet"
       ${FIRN} run ${SCENES}/angle_of_repose.lua --set fidelity=smoke --threads 1 --out ${WORK}/insert --overwrite)
# A --set no firn.params declares: bad usage, status 2, said once by rank 0.
expect("an undeclared --set" 2 "no firn.params call declares 'nonsense'"
       ${FIRN} run ${SCENES}/default.lua --set nonsense=1 --threads 1 --out ${WORK}/badset --overwrite)
expect("too many ranks" 0 "firn: warning: 2 particles over 2 MPI ranks is 1 a rank: below about 2000 a rank"
       ${FIRN} run ${SCENES}/../tests/scenes/ranks.lua --threads 1 --out ${WORK}/few --overwrite)
expect("firn.ranks()" 0 "result ranks = 2 -\nresult rank = 0 -"
       ${FIRN} run ${SCENES}/../tests/scenes/ranks.lua --threads 1 --out ${WORK}/ranks --overwrite)
