# scenes/angle_of_repose.lua: at smoke fidelity it runs, writes its CSV (with rows) and its particle and
# pedestal VTK series, and the angle of repose it prints is a finite number between 10 and 60 degrees
# (the paper: 24 - 36 deg; a smoke heap of a few hundred spheres is only a rough measure). The fast and
# paper fidelities pass `firn check` (their time steps are below the critical ones; nothing is stepped),
# and an unknown fidelity is refused with a message naming the known ones.
#
# This file is both: included by tests/CMakeLists.txt it adds the tests, and run as a script
#   cmake -DFIRN=... -DSCENE=... -DOUT=... -P angle_of_repose.cmake
# it runs the scene at smoke fidelity and checks what it wrote and printed.
if(CMAKE_SCRIPT_MODE_FILE)
  file(REMOVE_RECURSE ${OUT})
  execute_process(COMMAND ${FIRN} run ${SCENE} --set fidelity=smoke --threads 1 --out ${OUT}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "the scene failed (${rc}):\n${out}\n${err}")
  endif()
  foreach(f angle_of_repose.csv particles.pvd tool_pedestal.pvd particles_000000.vtp tool_pedestal_000000.vtp)
    if(NOT EXISTS ${OUT}/${f})
      file(GLOB written RELATIVE ${OUT} ${OUT}/*.pvd ${OUT}/*.csv)
      message(FATAL_ERROR "the scene did not write ${OUT}/${f} (it wrote: ${written})")
    endif()
  endforeach()
  file(STRINGS ${OUT}/angle_of_repose.csv rows)
  list(LENGTH rows row_count)
  list(GET rows 0 header)
  if(row_count LESS 10 OR NOT header STREQUAL "time_s,particles,kinetic_energy_J,max_speed_m_per_s")
    message(FATAL_ERROR "angle_of_repose.csv has ${row_count} lines, header '${header}'")
  endif()
  string(REGEX MATCH "result angle_of_repose = ([^ \n]+) deg" found "${out}")
  if(NOT found)
    message(FATAL_ERROR "no result angle_of_repose in:\n${out}")
  endif()
  set(angle ${CMAKE_MATCH_1})
  if(NOT angle MATCHES "^-?[0-9]+(\\.[0-9]*)?([eE][-+]?[0-9]+)?$")
    message(FATAL_ERROR "angle_of_repose = ${angle} is not a finite number:\n${out}")
  endif()
  if(NOT angle GREATER 10 OR NOT angle LESS 60)
    message(FATAL_ERROR "angle_of_repose = ${angle} deg is outside (10, 60) deg:\n${out}")
  endif()
  string(REGEX MATCH "result angle_of_repose_spread = ([^ \n]+) deg" found "${out}")
  if(NOT found)
    message(FATAL_ERROR "no result angle_of_repose_spread in:\n${out}")
  endif()
  message("angle of repose ${angle} deg, spread ${CMAKE_MATCH_1} deg")
  return()
endif()

set(FIRN_AOR_SCENE ${PROJECT_SOURCE_DIR}/scenes/angle_of_repose.lua)
add_test(NAME scene_angle_of_repose_smoke
         COMMAND ${CMAKE_COMMAND} -DFIRN=$<TARGET_FILE:firn> -DSCENE=${FIRN_AOR_SCENE}
                 -DOUT=${CMAKE_CURRENT_BINARY_DIR}/angle_of_repose_smoke -P ${CMAKE_CURRENT_LIST_FILE})
set_tests_properties(scene_angle_of_repose_smoke PROPERTIES TIMEOUT 300 ENVIRONMENT "OMP_WAIT_POLICY=passive")

foreach(fidelity fast paper)
  add_test(NAME scene_angle_of_repose_check_${fidelity}
           COMMAND $<TARGET_FILE:firn> check ${FIRN_AOR_SCENE} --set fidelity=${fidelity})
  set_tests_properties(scene_angle_of_repose_check_${fidelity} PROPERTIES TIMEOUT 60
                       PASS_REGULAR_EXPRESSION "check: ok, 1 simulation"
                       FAIL_REGULAR_EXPRESSION "time step above;would be unstable")
endforeach()

add_test(NAME scene_angle_of_repose_bad_fidelity
         COMMAND $<TARGET_FILE:firn> check ${FIRN_AOR_SCENE} --set fidelity=papr)
set_tests_properties(scene_angle_of_repose_bad_fidelity PROPERTIES TIMEOUT 60
                     PASS_REGULAR_EXPRESSION "fidelity must be smoke, fast or paper, got 'papr'")
