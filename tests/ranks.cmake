# Distributed runs (an MPI build only): the solver's particles and bonds at 1, 2 and 4 ranks
# (tests/mpi/ranks_check.cpp), `firn run` of the default scene at 1 and 3 ranks, ParaView reading
# the pieces as one dataset, and the refusals. Included after paraview.cmake (its function).
if(NOT FIRN_HAVE_MPI)
  return()
endif()
add_executable(firn_mpi_check ${CMAKE_CURRENT_SOURCE_DIR}/mpi/ranks_check.cpp)
target_link_libraries(firn_mpi_check PRIVATE firn::solver MPI::MPI_CXX)
target_compile_definitions(firn_mpi_check PRIVATE FIRN_TEST_PLUGIN_DIR="${FIRN_PLUGIN_BUILD_DIR}")
add_dependencies(firn_mpi_check ${FIRN_PLUGIN_TARGETS})
foreach(spec "settling;3000;1" "crushed;1200;1" "settling;1500;2" "drift;2000;1" "plate;800;1" "heap;6000;1")
  list(GET spec 0 case)
  list(GET spec 1 steps)
  list(GET spec 2 threads)
  add_test(NAME mpi_ranks_same_${case}_threads${threads}
           COMMAND ${CMAKE_COMMAND} -DCHECK=$<TARGET_FILE:firn_mpi_check> -DMPIEXEC=${MPIEXEC_EXECUTABLE}
                   -DCASE=${case} -DSTEPS=${steps} "-DRANKS=1;2;4" -DTHREADS=${threads}
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/mpi_${case}_${threads}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/mpi/ranks_same.cmake)
  set_tests_properties(mpi_ranks_same_${case}_threads${threads} PROPERTIES LABELS mpi RUN_SERIAL TRUE TIMEOUT 600)
endforeach()

set(FIRN_MPI_DEFAULT_OUT ${CMAKE_CURRENT_BINARY_DIR}/mpi_default)
add_test(NAME mpi_run_default_same
         COMMAND ${CMAKE_COMMAND} -DFIRN=$<TARGET_FILE:firn> -DMPIEXEC=${MPIEXEC_EXECUTABLE}
                 -DSCENE=${PROJECT_SOURCE_DIR}/scenes/default.lua -DSETS=time=4e-3 -DRESULT=floor_force_over_weight
                 -DWORK=${FIRN_MPI_DEFAULT_OUT} -P ${CMAKE_CURRENT_SOURCE_DIR}/mpi/run_same.cmake)
set_tests_properties(mpi_run_default_same PROPERTIES LABELS mpi RUN_SERIAL TRUE TIMEOUT 600
                     FIXTURES_SETUP firn_mpi_default_out)
# A tool under a load servo on bonded snow: the smoke tyre (its CSV, tool frames and results), at
# 1, 2 and 4 ranks.
add_test(NAME mpi_run_tyre_same
         COMMAND ${CMAKE_COMMAND} -DFIRN=$<TARGET_FILE:firn> -DMPIEXEC=${MPIEXEC_EXECUTABLE}
                 -DSCENE=${PROJECT_SOURCE_DIR}/scenes/tyre.lua -DSETS=fidelity=smoke -DRESULT=mean_load "-DMORE=2;4"
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/mpi_tyre -P ${CMAKE_CURRENT_SOURCE_DIR}/mpi/run_same.cmake)
set_tests_properties(mpi_run_tyre_same PROPERTIES LABELS mpi RUN_SERIAL TRUE TIMEOUT 600)
# The paper's unconfined compression, briefly: bonded snow, a plate; its bond frames in pieces,
# which ParaView reads as one network (357 bonds, 714 points).
set(FIRN_MPI_UNCONFINED_OUT ${CMAKE_CURRENT_BINARY_DIR}/mpi_unconfined)
add_test(NAME mpi_run_unconfined_same
         COMMAND ${CMAKE_COMMAND} -DFIRN=$<TARGET_FILE:firn> -DMPIEXEC=${MPIEXEC_EXECUTABLE}
                 -DSCENE=${PROJECT_SOURCE_DIR}/scenes/unconfined_compression.lua -DSETS=strain=0.002
                 -DRESULT=compressive_strength -DWORK=${FIRN_MPI_UNCONFINED_OUT}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/mpi/run_same.cmake)
set_tests_properties(mpi_run_unconfined_same PROPERTIES LABELS mpi RUN_SERIAL TRUE TIMEOUT 600
                     FIXTURES_SETUP firn_mpi_unconfined_out)
firn_paraview_check(paraview_reads_mpi_bond_pieces firn_mpi_unconfined_out ${FIRN_MPI_UNCONFINED_OUT}/ranks3/bonds.pvd 714
                    broken,break_time,stress_ratio,normal_force,shear_force)
# A heap poured by built-in insertion (sim:insert) onto a meshed pedestal, measured with
# sim:particles_in: the smoke angle of repose.
add_test(NAME mpi_run_repose_same
         COMMAND ${CMAKE_COMMAND} -DFIRN=$<TARGET_FILE:firn> -DMPIEXEC=${MPIEXEC_EXECUTABLE}
                 -DSCENE=${PROJECT_SOURCE_DIR}/scenes/angle_of_repose.lua -DSETS=fidelity=smoke -DRESULT=angle_of_repose
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/mpi_repose -P ${CMAKE_CURRENT_SOURCE_DIR}/mpi/run_same.cmake)
set_tests_properties(mpi_run_repose_same PROPERTIES LABELS mpi RUN_SERIAL TRUE TIMEOUT 600)
# A periodic strip with a mesh tool: the smoke blade.
add_test(NAME mpi_run_blade_same
         COMMAND ${CMAKE_COMMAND} -DFIRN=$<TARGET_FILE:firn> -DMPIEXEC=${MPIEXEC_EXECUTABLE}
                 -DSCENE=${PROJECT_SOURCE_DIR}/scenes/blade.lua -DSETS=fidelity=smoke -DRESULT=draft_per_width
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/mpi_blade -P ${CMAKE_CURRENT_SOURCE_DIR}/mpi/run_same.cmake)
set_tests_properties(mpi_run_blade_same PROPERTIES LABELS mpi RUN_SERIAL TRUE TIMEOUT 600)
# A periodic strip of bonded spheres drained through a remove face and into a sink.
add_test(NAME mpi_run_domain_same
         COMMAND ${CMAKE_COMMAND} -DFIRN=$<TARGET_FILE:firn> -DMPIEXEC=${MPIEXEC_EXECUTABLE}
                 -DSCENE=${CMAKE_CURRENT_SOURCE_DIR}/scenes/domain.lua -DSETS=case=strip -DRESULT=removed_by_pit
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/mpi_domain -P ${CMAKE_CURRENT_SOURCE_DIR}/mpi/run_same.cmake)
set_tests_properties(mpi_run_domain_same PROPERTIES LABELS mpi RUN_SERIAL TRUE TIMEOUT 600)
firn_paraview_check(paraview_reads_mpi_pieces firn_mpi_default_out ${FIRN_MPI_DEFAULT_OUT}/ranks3/particles.pvd 1000
                    id,radius,velocity,angular_velocity,force)

add_test(NAME mpi_refusals
         COMMAND ${CMAKE_COMMAND} -DFIRN=$<TARGET_FILE:firn> -DMPIEXEC=${MPIEXEC_EXECUTABLE}
                 -DSCENES=${PROJECT_SOURCE_DIR}/scenes -DWORK=${CMAKE_CURRENT_BINARY_DIR}/mpi_refusals
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/mpi/refusals.cmake)
set_tests_properties(mpi_refusals PROPERTIES LABELS mpi RUN_SERIAL TRUE TIMEOUT 300)

# Checkpoints over ranks (a manifest and a file a rank): a run stopped by SIGUSR1 to mpirun (which
# passes it on; exit 138), or killed outright with every rank, and resumed on as many ranks gives
# every file and result of the uninterrupted run, byte for byte; another rank count, or one
# process, is refused (tests/scripts/resume_check.sh).
foreach(spec "usr1_direct_shear;direct_shear.lua;USR1;2;3" "kill_tyre;tyre.lua;KILL;3;2")
  list(GET spec 0 name)
  list(GET spec 1 scene)
  list(GET spec 2 signal)
  list(GET spec 3 ranks)
  list(GET spec 4 other)
  set(sets)
  if(scene STREQUAL "tyre.lua")
    set(sets --set travel=0.003)
  endif()
  add_test(NAME mpi_checkpoint_${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/resume_check.sh $<TARGET_FILE:firn> ${PROJECT_SOURCE_DIR}/scenes
                   ${scene} ${CMAKE_CURRENT_BINARY_DIR}/mpi_checkpoint_${name} ${signal} ${sets})
  set_tests_properties(mpi_checkpoint_${name} PROPERTIES LABELS mpi RUN_SERIAL TRUE TIMEOUT 600
                       PASS_REGULAR_EXPRESSION "^ok: |\nok: " FAIL_REGULAR_EXPRESSION "FAIL:"
                       ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMP_WAIT_POLICY=passive;FIRN_LAUNCH=${MPIEXEC_EXECUTABLE} --oversubscribe -np ${ranks};FIRN_LAUNCH_OTHER=${MPIEXEC_EXECUTABLE} --oversubscribe -np ${other}")
endforeach()
# SIGTERM (or Ctrl-C at a terminal) to scripts/firn-mpirun, which hands it to mpirun as SIGUSR1:
# the same checkpoint and resume, exit 143.
add_test(NAME mpi_checkpoint_wrapper_term_direct_shear
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/resume_check.sh $<TARGET_FILE:firn> ${PROJECT_SOURCE_DIR}/scenes
                 direct_shear.lua ${CMAKE_CURRENT_BINARY_DIR}/mpi_checkpoint_wrapper TERM)
set_tests_properties(mpi_checkpoint_wrapper_term_direct_shear PROPERTIES LABELS mpi RUN_SERIAL TRUE TIMEOUT 600
                     PASS_REGULAR_EXPRESSION "^ok: |\nok: " FAIL_REGULAR_EXPRESSION "FAIL:"
                     ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMP_WAIT_POLICY=passive;FIRN_LAUNCH=${PROJECT_SOURCE_DIR}/scripts/firn-mpirun --oversubscribe -np 2")
