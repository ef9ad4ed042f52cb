# Checkpoints: a run killed mid-way (SIGKILL, or SIGINT which writes a checkpoint and
# exits with 130) and resumed gives the same files and results, byte for byte, as an
# uninterrupted run; a full disk stops the run with a message and keeps the checkpoint.
# The scenes cover callbacks that switch phases and tool motions (direct shear),
# random numbers and particles added in callbacks (angle of repose), and a tool moved
# by a Lua function of time with a servo in Lua (tyre).
set(FIRN_SCENE_DIR ${PROJECT_SOURCE_DIR}/scenes)

function(firn_resume_test name scene signal)
  add_test(NAME checkpoint_${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/resume_check.sh $<TARGET_FILE:firn> ${FIRN_SCENE_DIR}
                   ${scene} ${CMAKE_CURRENT_BINARY_DIR}/checkpoint_${name} ${signal} ${ARGN})
  set_tests_properties(checkpoint_${name} PROPERTIES TIMEOUT 300 PASS_REGULAR_EXPRESSION "^ok: |\nok: "
                       FAIL_REGULAR_EXPRESSION "FAIL:")
endfunction()

firn_resume_test(kill_direct_shear direct_shear.lua KILL)
firn_resume_test(interrupt_angle_of_repose angle_of_repose.lua INT --set count=120)
# SIGTERM, what a batch system sends at its time limit: the same as Ctrl-C, exit status 143.
firn_resume_test(terminate_direct_shear direct_shear.lua TERM)
# Killed in the settling loop, which reads the spheres the callbacks fed after each finished
# sim:run: the resume must answer those reads from its journal (they failed: "no particle 17").
firn_resume_test(kill_angle_of_repose_settling angle_of_repose.lua KILL --set count=120)
set_tests_properties(checkpoint_kill_angle_of_repose_settling PROPERTIES ENVIRONMENT RESUME_AT=90)
firn_resume_test(kill_tyre tyre.lua KILL --set travel=0.003)
firn_resume_test(full_disk direct_shear.lua DISK)
