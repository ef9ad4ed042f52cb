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
# A rank that fails ends the job with its message (no hang), and the checkpoint written before
# stays: a manifest and both ranks' files.
file(REMOVE_RECURSE ${WORK}/failing)
expect("a failing rank" 1 "firn: rank 1 of 2: .*rank 1 fails on purpose"
       ${FIRN} run ${SCENES}/../tests/scenes/failing_rank.lua --threads 1 --out ${WORK}/failing --checkpoint-every 1e-6)
foreach(f checkpoint.firn checkpoint_ranks/a_r0000.firn checkpoint_ranks/a_r0001.firn)
  if(NOT EXISTS ${WORK}/failing/${f})
    message(FATAL_ERROR "FAIL: the failed job did not keep ${f}")
  endif()
endforeach()
# A scene that adds particles itself after the split: refused on every rank, status 1.
expect("particles added after the split" 1 "sim:run: adding particles after the run has been split over the ranks is not distributed"
       ${FIRN} run ${SCENES}/../tests/scenes/feed_after_split.lua --threads 1 --out ${WORK}/feed --overwrite)
# A --set no firn.params declares: bad usage, status 2, said once by rank 0.
expect("an undeclared --set" 2 "no firn.params call declares 'nonsense'"
       ${FIRN} run ${SCENES}/default.lua --set nonsense=1 --threads 1 --out ${WORK}/badset --overwrite)
expect("too many ranks" 0 "firn: warning: 2 particles over 2 MPI ranks is 1 a rank: below about 2000 a rank"
       ${FIRN} run ${SCENES}/../tests/scenes/ranks.lua --threads 1 --out ${WORK}/few --overwrite)
expect("firn.ranks()" 0 "result ranks = 2 -\nresult rank = 0 -"
       ${FIRN} run ${SCENES}/../tests/scenes/ranks.lua --threads 1 --out ${WORK}/ranks --overwrite)
