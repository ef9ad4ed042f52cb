# `firn sweep` (docs/sweep.md): a 2 x 2 grid of tests/scenes/sweep_toy.lua run 2 at a time, a
# sweep where one value makes the scene fail, bad usage, and the help.
#
# This file is both: included by tests/CMakeLists.txt it adds the tests, and run as a script
#   cmake -DFIRN=... -DSCENE=... -DWORKDIR=... "-DARGS=a|b|..." -DEXPECT_RC=N -DCHECK=grid|failed|usage|help
#         [-DTABLE=DIR] [-DEXPECT_OUTPUT=regex] -P sweep.cmake
# it runs `firn sweep SCENE ARGS...` in WORKDIR, expects exit status EXPECT_RC and output matching
# EXPECT_OUTPUT, and checks the table DIR/sweep.csv (and sweep.md) that CHECK describes.
if(CMAKE_SCRIPT_MODE_FILE)
  cmake_policy(SET CMP0007 NEW)  # list() keeps the empty cells of a CSV row
  set(number "^-?[0-9]+(\\.[0-9]*)?([eE][-+]?[0-9]+)?$")
  # Fails unless `value` is a finite number in (low, high).
  function(expect_number what value low high)
    if(NOT value MATCHES "${number}")
      message(FATAL_ERROR "${what} = '${value}' is not a finite number")
    endif()
    if(NOT value GREATER low OR NOT value LESS high)
      message(FATAL_ERROR "${what} = ${value} is outside (${low}, ${high})")
    endif()
  endfunction()
  # The lines of DIR/sweep.csv into `lines` (header first); fails unless there are `rows` rows.
  function(read_table dir rows)
    if(NOT EXISTS ${dir}/sweep.csv OR NOT EXISTS ${dir}/sweep.md)
      message(FATAL_ERROR "no ${dir}/sweep.csv or sweep.md")
    endif()
    file(STRINGS ${dir}/sweep.csv csv)
    list(LENGTH csv count)
    math(EXPR expected "${rows} + 1")
    if(NOT count EQUAL expected)
      message(FATAL_ERROR "sweep.csv has ${count} lines, not a header and ${rows} rows:\n${csv}")
    endif()
    file(STRINGS ${dir}/sweep.md md REGEX "^\\| [0-9]+ \\|")
    list(LENGTH md md_rows)
    if(NOT md_rows EQUAL rows)
      message(FATAL_ERROR "sweep.md has ${md_rows} table rows, not ${rows}")
    endif()
    set(lines "${csv}" PARENT_SCOPE)
  endfunction()

  file(MAKE_DIRECTORY ${WORKDIR})
  string(REPLACE "|" ";" args "${ARGS}")
  execute_process(COMMAND ${FIRN} sweep ${SCENE} ${args} WORKING_DIRECTORY ${WORKDIR}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message("${out}${err}")
  if(NOT rc EQUAL EXPECT_RC)
    message(FATAL_ERROR "firn sweep exited with ${rc}, not ${EXPECT_RC}")
  endif()
  if(EXPECT_OUTPUT AND NOT "${out}${err}" MATCHES "${EXPECT_OUTPUT}")
    message(FATAL_ERROR "the output does not match '${EXPECT_OUTPUT}'")
  endif()

  if(CHECK STREQUAL "grid")
    read_table(${TABLE} 4)
    list(GET lines 0 header)
    set(want "run,layers,speed,particles,distance_m,kinetic_energy_J,wall_time_s,particle_steps_per_s,timestep_fraction,exit_status,error")
    if(NOT header STREQUAL want)
      message(FATAL_ERROR "header\n  ${header}\nis not\n  ${want}")
    endif()
    # The first --set varies slowest; particles = 9 x layers + 1, distance = speed x 1e-4 s.
    set(want_layers 1 1 2 2)
    set(want_speed 0.1 0.2 0.1 0.2)
    set(distance_low 0.9e-5 1.8e-5 0.9e-5 1.8e-5)  # within 10 % of speed x time
    set(distance_high 1.1e-5 2.2e-5 1.1e-5 2.2e-5)
    foreach(i RANGE 1 4)
      list(GET lines ${i} line)
      string(REPLACE "," ";" cells "${line},")
      list(GET cells 0 run)
      list(GET cells 1 layers)
      list(GET cells 2 speed)
      list(GET cells 3 particles)
      list(GET cells 4 distance)
      list(GET cells 5 energy)
      list(GET cells 6 wall)
      list(GET cells 7 rate)
      list(GET cells 8 fraction)
      list(GET cells 9 status)
      math(EXPR k "${i} - 1")
      list(GET want_layers ${k} l)
      list(GET want_speed ${k} s)
      if(NOT run EQUAL i OR NOT layers STREQUAL l OR NOT speed STREQUAL s OR NOT status EQUAL 0)
        message(FATAL_ERROR "row ${i} is not run ${i} with layers=${l}, speed=${s}, exit status 0: ${line}")
      endif()
      math(EXPR want_particles "9 * ${l} + 1")
      if(NOT particles EQUAL want_particles)
        message(FATAL_ERROR "run ${i}: particles = ${particles}, not ${want_particles}")
      endif()
      list(GET distance_low ${k} low)
      list(GET distance_high ${k} high)
      expect_number("run ${i}: distance_m" "${distance}" ${low} ${high})
      expect_number("run ${i}: kinetic_energy_J" "${energy}" 0 1)
      expect_number("run ${i}: wall_time_s" "${wall}" 0 100)
      expect_number("run ${i}: particle_steps_per_s" "${rate}" 0 1e12)
      expect_number("run ${i}: timestep_fraction" "${fraction}" 0 1)
    endforeach()
    foreach(n 001 002 003 004)
      file(STRINGS ${TABLE}/run_${n}/log.txt log REGEX "^result distance = ")
      if(NOT log)
        message(FATAL_ERROR "${TABLE}/run_${n}/log.txt has no result line")
      endif()
    endforeach()
  elseif(CHECK STREQUAL "failed")
    read_table(${TABLE} 2)
    list(GET lines 0 header)
    list(GET lines 1 passed)
    list(GET lines 2 failed)
    if(NOT header MATCHES "^run,dt,particles,distance_m,kinetic_energy_J,wall_time_s,particle_steps_per_s,timestep_fraction,exit_status,error$")
      message(FATAL_ERROR "bad header: ${header}")
    endif()
    if(NOT passed MATCHES "^1,1e-7,19,[^,]+,[^,]+,[^,]+,[^,]+,[^,]+,0,$")
      message(FATAL_ERROR "run 1 did not pass with its results: ${passed}")
    endif()
    # The refused time step: no results, status 1, the error's first line (quoted: it has commas).
    if(NOT failed MATCHES "^2,1e-4,,,,[^,]+,,,1,\"[^\"]*sweep_toy.lua:[0-9]+: sim:run: time step 0.0001 s is [^\"]* x the critical step")
      message(FATAL_ERROR "run 2 is not a failed row with the error: ${failed}")
    endif()
  elseif(CHECK STREQUAL "usage")
    if(TABLE AND EXISTS ${TABLE})
      message(FATAL_ERROR "bad usage created ${TABLE}")
    endif()
  endif()
  return()
endif()

set(FIRN_SWEEP_TOY ${CMAKE_CURRENT_SOURCE_DIR}/scenes/sweep_toy.lua)
set(FIRN_SWEEP_OUT ${CMAKE_CURRENT_BINARY_DIR}/sweep_out)

# firn_sweep_test(NAME STATUS CHECK "ARGS|..." [TABLE DIR] [WORKDIR DIR] [OUTPUT regex])
function(firn_sweep_test name status check args)
  cmake_parse_arguments(T "" "TABLE;WORKDIR;OUTPUT" "" ${ARGN})
  if(NOT T_WORKDIR)
    set(T_WORKDIR ${FIRN_SWEEP_OUT})
  endif()
  add_test(NAME sweep_${name}
           COMMAND ${CMAKE_COMMAND} -DFIRN=$<TARGET_FILE:firn> -DSCENE=${FIRN_SWEEP_TOY} -DWORKDIR=${T_WORKDIR}
                   "-DARGS=${args}" -DEXPECT_RC=${status} -DCHECK=${check} -DTABLE=${T_TABLE}
                   "-DEXPECT_OUTPUT=${T_OUTPUT}" -P ${CMAKE_CURRENT_SOURCE_DIR}/sweep.cmake)
  set_tests_properties(sweep_${name} PROPERTIES TIMEOUT 120 ENVIRONMENT "OMP_WAIT_POLICY=passive")
endfunction()

# A 2 x 2 grid, 2 runs at a time, with a fixed override (time).
firn_sweep_test(grid 0 grid "--set|layers=1,2|--set|speed=0.1,0.2|--set|time=1e-4|--jobs|2|--threads|1|--out|${FIRN_SWEEP_OUT}/grid"
                TABLE ${FIRN_SWEEP_OUT}/grid
                OUTPUT "sweep: run 4/4 \\(layers=2, speed=0.2\\) done in [0-9.]+ s: particles = 19, distance = [^\n]* m")
# dt=1e-4 is refused by sim:run: exit status 1, the table still has both rows. No --out:
# the default folder out/sweep_sweep_toy.
firn_sweep_test(failed_run 1 failed "--set|dt=1e-7,1e-4|--set|layers=2|--jobs|2|--threads|1"
                WORKDIR ${FIRN_SWEEP_OUT}/default_dir TABLE ${FIRN_SWEEP_OUT}/default_dir/out/sweep_sweep_toy
                OUTPUT "sweep: run 2/2 \\(dt=1e-4\\) failed \\(exit status 1\\) in [0-9.]+ s: [^\n]*time step")
# Bad usage: exit status 2, a message, and nothing run or written.
firn_sweep_test(usage_no_equals 2 usage "--set|layers|--out|${FIRN_SWEEP_OUT}/usage"
                TABLE ${FIRN_SWEEP_OUT}/usage OUTPUT "--set: expects KEY=V1,V2,..., got 'layers' \\(no '='\\)")
firn_sweep_test(usage_empty_list 2 usage "--set|layers=|--out|${FIRN_SWEEP_OUT}/usage"
                TABLE ${FIRN_SWEEP_OUT}/usage OUTPUT "key 'layers' has an empty value list")
firn_sweep_test(usage_empty_value 2 usage "--set|layers=1,,2|--out|${FIRN_SWEEP_OUT}/usage"
                TABLE ${FIRN_SWEEP_OUT}/usage OUTPUT "key 'layers' has an empty value in 'layers=1,,2'")
firn_sweep_test(usage_repeated_key 2 usage "--set|layers=1|--set|layers=2|--out|${FIRN_SWEEP_OUT}/usage"
                TABLE ${FIRN_SWEEP_OUT}/usage OUTPUT "key 'layers' is given twice")
firn_sweep_test(usage_bad_jobs 2 usage "--set|layers=1,2|--jobs|0|--out|${FIRN_SWEEP_OUT}/usage"
                TABLE ${FIRN_SWEEP_OUT}/usage OUTPUT "--jobs")
add_test(NAME sweep_usage_missing_scene
         COMMAND ${CMAKE_COMMAND} -DFIRN=$<TARGET_FILE:firn> -DSCENE=${CMAKE_CURRENT_SOURCE_DIR}/scenes/no_such_scene.lua
                 -DWORKDIR=${FIRN_SWEEP_OUT} "-DARGS=--set|layers=1,2" -DEXPECT_RC=2 -DCHECK=usage
                 "-DEXPECT_OUTPUT=File does not exist" -P ${CMAKE_CURRENT_SOURCE_DIR}/sweep.cmake)
set_tests_properties(sweep_usage_missing_scene PROPERTIES TIMEOUT 60 ENVIRONMENT "OMP_WAIT_POLICY=passive")
firn_sweep_test(help 0 help "--help" OUTPUT "Run a scene over a grid.*--jobs.*sweep\\.csv.*Exit status")
