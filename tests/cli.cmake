# The firn program's exit codes: 0 ok, 1 the scene failed, 2 bad usage.
# Each test runs firn under sh and checks the status (and some output).
set(FIRN_CLI_SCENES ${CMAKE_CURRENT_SOURCE_DIR}/scenes)
set(FIRN_CLI_OUT ${CMAKE_CURRENT_BINARY_DIR}/cli_out)

# firn_cli_test(NAME STATUS "ARGS"): runs `firn ARGS` and expects exit status STATUS.
function(firn_cli_test name status args)
  add_test(NAME cli_${name}
           COMMAND sh -c "\"$<TARGET_FILE:firn>\" ${args}; test $? -eq ${status}"
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(cli_${name} PROPERTIES TIMEOUT 120)
endfunction()

# --overwrite: a run again into its folder replaces the files the last ctest left there.
firn_cli_test(run_ok 0 "run \"${FIRN_CLI_SCENES}/small.lua\" --threads 1 --set time=2e-4 --out \"${FIRN_CLI_OUT}\" --overwrite")
firn_cli_test(check_ok 0 "check \"${FIRN_CLI_SCENES}/small.lua\" --set layers=2")
firn_cli_test(info_ok 0 "info")
firn_cli_test(help_ok 0 "run --help")
firn_cli_test(exit_scene_error 1 "run \"${FIRN_CLI_SCENES}/bad_runtime.lua\" --threads 1")
firn_cli_test(exit_check_refused_time_step 1 "check \"${FIRN_CLI_SCENES}/bad_timestep_refused.lua\"")
firn_cli_test(exit_undeclared_set 2 "check \"${FIRN_CLI_SCENES}/small.lua\" --set bogus=1")
firn_cli_test(exit_undeclared_set_run 2 "run \"${FIRN_CLI_SCENES}/small.lua\" --set bogus=1 --threads 1 --out \"${FIRN_CLI_OUT}_bogus\"")
firn_cli_test(exit_bad_usage 2 "run --bogus")
firn_cli_test(exit_unknown_command 2 "rnu scene.lua")
add_test(NAME cli_unknown_command_is_named COMMAND $<TARGET_FILE:firn> rnu scene.lua)
set_tests_properties(cli_unknown_command_is_named PROPERTIES TIMEOUT 60
                     PASS_REGULAR_EXPRESSION "firn: unknown command 'rnu' \\(did you mean 'run'\\?\\)[;] the commands: run, check, sweep, calibrate, report, info, doc\n")
firn_cli_test(exit_no_subcommand 2 "")
firn_cli_test(exit_missing_scene 2 "run \"${FIRN_CLI_SCENES}/no_such_scene.lua\"")
firn_cli_test(exit_missing_argument 2 "run")
firn_cli_test(exit_malformed_set 2 "check \"${FIRN_CLI_SCENES}/small.lua\" --set time")
firn_cli_test(exit_bad_threads 2 "run \"${FIRN_CLI_SCENES}/small.lua\" --threads 0")

# What the commands print, beside their status.
add_test(NAME cli_run_prints_results
         COMMAND $<TARGET_FILE:firn> run ${FIRN_CLI_SCENES}/small.lua --threads 1 --set time=2e-4
                 --out ${FIRN_CLI_OUT}_results --overwrite
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(cli_run_prints_results PROPERTIES TIMEOUT 120
                     PASS_REGULAR_EXPRESSION "result steps = 2000 -")
add_test(NAME cli_check_prints_plan
         COMMAND $<TARGET_FILE:firn> check ${FIRN_CLI_SCENES}/small.lua
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(cli_check_prints_plan PROPERTIES
                     PASS_REGULAR_EXPRESSION "time step: 1e-07 s = [^\n]*limited by[^\n]*\n.*check: ok")
add_test(NAME cli_scene_error_names_line
         COMMAND $<TARGET_FILE:firn> check ${FIRN_CLI_SCENES}/bad_unknown_key.lua)
set_tests_properties(cli_scene_error_names_line PROPERTIES
                     PASS_REGULAR_EXPRESSION "bad_unknown_key.lua:2: firn.material: unknown key 'densty'")
# FIRN_PLUGIN_PATH entries come first, in order, before the directory beside the executable.
add_test(NAME cli_info_plugin_path
         COMMAND ${CMAKE_COMMAND} -E env FIRN_PLUGIN_PATH=/firn/first:/firn/second $<TARGET_FILE:firn> info)
set_tests_properties(cli_info_plugin_path PROPERTIES
                     PASS_REGULAR_EXPRESSION "  /firn/first[^\n]*\n  /firn/second[^\n]*\n  [^\n]*/plugins.*plugins found: [1-9].*hertz_mindlin")

# A tool velocity function that fails mid-run (a Lua error, or a value that is not finite), on 1
# and 2 threads: exit status 1 (not an abort from an exception leaving the threads' region), a
# message naming the function's file and line and the simulated time, and the frames written
# before it still there.
foreach(fail error nan)
  foreach(threads 1 2)
    set(out ${FIRN_CLI_OUT}_tool_velocity_${fail}_${threads})
    add_test(NAME cli_tool_velocity_fails_${fail}_${threads}_threads
             COMMAND sh -c "rm -rf '${out}'; \"$<TARGET_FILE:firn>\" run \"${FIRN_CLI_SCENES}/bad_tool_velocity.lua\" --set fail=${fail} --threads ${threads} --out '${out}' 2>&1; status=$?; echo \"status $status\"; grep -c 'DataSet ' '${out}/particles.pvd'"
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/scenes)
    set_tests_properties(cli_tool_velocity_fails_${fail}_${threads}_threads PROPERTIES TIMEOUT 120
      PASS_REGULAR_EXPRESSION "bad_tool_velocity.lua:12\\)[^\n]*at t = 0.000(19|20)[0-9]* s[^\n]*\nstatus 1\n[2-9]\n")
  endforeach()
endforeach()

# `require "lib.NAME"` finds Firn's scenes/lib from a scene in another folder; lib.fidelity's
# choice, override and errors (naming the scene's line).
add_test(NAME cli_require_scene_lib
         COMMAND $<TARGET_FILE:firn> run ${FIRN_CLI_SCENES}/require_lib.lua --set speed=3 --overwrite --out ${FIRN_CLI_OUT}_require)
set_tests_properties(cli_require_scene_lib PROPERTIES TIMEOUT 60 PASS_REGULAR_EXPRESSION "result speed = 3 m/s")
add_test(NAME cli_require_scene_lib_unknown_fidelity
         COMMAND sh -c "\"$<TARGET_FILE:firn>\" check \"${FIRN_CLI_SCENES}/require_lib.lua\" --set fidelity=paper 2>&1; echo status $?")
set_tests_properties(cli_require_scene_lib_unknown_fidelity PROPERTIES TIMEOUT 60
                     PASS_REGULAR_EXPRESSION "require_lib.lua:5: fidelity must be smoke or fast, got 'paper'\nstatus 1")
add_test(NAME cli_fidelity_override_negative
         COMMAND sh -c "\"$<TARGET_FILE:firn>\" check \"${PROJECT_SOURCE_DIR}/scenes/plow.lua\" --set depth=-1 2>&1; echo status $?")
set_tests_properties(cli_fidelity_override_negative PROPERTIES TIMEOUT 60
                     PASS_REGULAR_EXPRESSION "plow.lua:[0-9]+: depth must be >= 0 \\(0: the fidelity's\\), got -1[^\n]*\nstatus 1")
# firn-bench parses its command line like firn (CLI11): bad usage is exit status 2 with a
# message naming the option, before any benchmark runs.
function(firn_bench_cli_test name status args regex)
  # The status is printed: with a PASS_REGULAR_EXPRESSION ctest ignores the exit code.
  add_test(NAME cli_bench_${name} COMMAND sh -c "\"$<TARGET_FILE:firn-bench>\" ${args} 2>&1; echo \"exit status $?\"")
  set_tests_properties(cli_bench_${name} PROPERTIES TIMEOUT 60 PASS_REGULAR_EXPRESSION "${regex}.*exit status ${status}\n")
endfunction()
firn_bench_cli_test(bad_steps 2 "--steps abc" "--steps: Value abc")
firn_bench_cli_test(bad_threads 2 "--threads 1,0" "--threads: Value 0 not in range")
firn_bench_cli_test(unknown_benchmark 2 "granualr" "benchmark: granualr not in .granular,bonded,tools,far,pour,sizes,all,features.")
firn_bench_cli_test(help 0 "--help" "Usage: firn-bench .*--no-side-by-side")

# A build without MPI started by mpirun -np 2 (or srun with 2 tasks) refuses instead of running
# two copies of the scene into one folder; -np 1 runs as usual, and so does a batch script that
# starts it once (SLURM_NTASKS is set there too).
if(NOT FIRN_HAVE_MPI)  # (an MPI build runs the ranks: tests/ranks.cmake)
  add_test(NAME cli_refuses_mpi_ranks
           COMMAND sh -c "OMPI_COMM_WORLD_SIZE=2 \"$<TARGET_FILE:firn>\" run \"${FIRN_CLI_SCENES}/small.lua\" --out '${FIRN_CLI_OUT}_mpi' 2>&1; echo \"status $?\"; test ! -e '${FIRN_CLI_OUT}_mpi/run.json' && echo 'nothing written'")
  set_tests_properties(cli_refuses_mpi_ranks PROPERTIES TIMEOUT 60
    PASS_REGULAR_EXPRESSION "started as one of 2 MPI processes[^\n]*no MPI[^\n]*\nstatus 2\nnothing written")
endif()
add_test(NAME cli_one_mpi_rank_runs
         COMMAND sh -c "OMPI_COMM_WORLD_SIZE=1 SLURM_NTASKS=4 \"$<TARGET_FILE:firn>\" check \"${FIRN_CLI_SCENES}/small.lua\"")
set_tests_properties(cli_one_mpi_rank_runs PROPERTIES TIMEOUT 60 PASS_REGULAR_EXPRESSION "check: ok")

# A NaN result fails the run unless the scene expects it; absurd physical values are refused
# by the schema's bounds, naming the key.
add_test(NAME cli_nan_result_fails
         COMMAND sh -c "\"$<TARGET_FILE:firn>\" run \"${FIRN_CLI_SCENES}/nan_result.lua\" --overwrite --out '${FIRN_CLI_OUT}_nan' 2>&1; echo \"status $?\"; grep -c '\"status\": \"failed\"' '${FIRN_CLI_OUT}_nan/run.json'")
set_tests_properties(cli_nan_result_fails PROPERTIES TIMEOUT 60
  PASS_REGULAR_EXPRESSION "result empty_mean = -?nan[^\n]*\n[^\n]*firn: result empty_mean is not a number \\(NaN\\)[^\n]*\nstatus 1\n1")
add_test(NAME cli_nan_result_expected
         COMMAND sh -c "\"$<TARGET_FILE:firn>\" run \"${FIRN_CLI_SCENES}/nan_result.lua\" --set expected=true --overwrite --out '${FIRN_CLI_OUT}_nan_ok' 2>&1; echo \"status $?\"")
set_tests_properties(cli_nan_result_expected PROPERTIES TIMEOUT 60 PASS_REGULAR_EXPRESSION "result empty_mean = -?nan[^\n]*\nstatus 0")
add_test(NAME cli_radius_out_of_bounds
         COMMAND sh -c "\"$<TARGET_FILE:firn>\" check \"${FIRN_CLI_SCENES}/nan_result.lua\" --set big=true 2>&1; echo \"status $?\"")
set_tests_properties(cli_radius_out_of_bounds PROPERTIES TIMEOUT 60
  PASS_REGULAR_EXPRESSION "nan_result.lua:7: sim:particles: key 'radius' = 1e\\+200 m is beyond the physical bounds in \\(0, 10\\][^\n]*firn run --force runs it anyway\nstatus 1")
# --force runs it with a warning; the sphere's NaN kinetic energy then fails the run at its result.
add_test(NAME cli_radius_forced
         COMMAND sh -c "\"$<TARGET_FILE:firn>\" run \"${FIRN_CLI_SCENES}/nan_result.lua\" --set big=true --force --overwrite --out '${FIRN_CLI_OUT}_forced' 2>&1; echo \"status $?\"")
set_tests_properties(cli_radius_forced PROPERTIES TIMEOUT 60
  PASS_REGULAR_EXPRESSION "firn: warning: sim:particles: key 'radius' = 1e\\+200 m is beyond the physical bounds [^\n]*run anyway \\(--force\\)\n.*status 1")

# Particles added overlapping (at the start, or between runs) or behind a wall are refused,
# naming them; start_overlap allows a larger overlap.
foreach(case pair wall later tool)
  add_test(NAME cli_start_overlap_${case}
           COMMAND sh -c "\"$<TARGET_FILE:firn>\" run \"${FIRN_CLI_SCENES}/start_overlap.lua\" --set case=${case} --overwrite --out '${FIRN_CLI_OUT}_overlap_${case}' 2>&1; echo \"status $?\"")
endforeach()
set_tests_properties(cli_start_overlap_pair PROPERTIES TIMEOUT 60 PASS_REGULAR_EXPRESSION
  "start_overlap.lua:[0-9]+: sim:run: 1 place where particles were added overlap by more than 1 % of a radius, or start behind a wall; the worst: particle 1 at [^\n]* and particle 2 at [^\n]* overlap by 2.5e-05 m, 5 % of the smaller radius[^\n]*\nstatus 1")
set_tests_properties(cli_start_overlap_wall PROPERTIES TIMEOUT 60 PASS_REGULAR_EXPRESSION
  "the worst: particle 1 at [^\n]* is behind wall 'floor'[^\n]*\nstatus 1")
set_tests_properties(cli_start_overlap_tool PROPERTIES TIMEOUT 60 PASS_REGULAR_EXPRESSION
  "the worst: particle 1 at [^\n]* overlaps tool 'plate' by 0.0005 m, 100 % of its radius[^\n]*\nstatus 1")
set_tests_properties(cli_start_overlap_later PROPERTIES TIMEOUT 60 PASS_REGULAR_EXPRESSION
  "start_overlap.lua:21: sim:run: [^\n]*particle 1 at [^\n]* and particle 2 at [^\n]* overlap by 0.00075 m, 150 % [^\n]*\nstatus 1")
add_test(NAME cli_start_overlap_allowed
         COMMAND $<TARGET_FILE:firn> run ${FIRN_CLI_SCENES}/start_overlap.lua --set allow=0.1 --overwrite --out ${FIRN_CLI_OUT}_overlap_ok)
set_tests_properties(cli_start_overlap_allowed PROPERTIES TIMEOUT 60 PASS_REGULAR_EXPRESSION "result particles = 2 -")

# The man page (where help2man is): generated from the help, a section for each subcommand that
# `firn --help` lists, and the pointer to the documentation.
if(FIRN_HELP2MAN)
  add_test(NAME cli_man_page
           COMMAND bash -c "for c in run check sweep calibrate report info doc; do grep -qx \".SS $c\" \"$1\" || { echo \"FAIL: no section for $c\"; exit 1; }; done; grep -q '^\\.SH \"SEE ALSO\"' \"$1\" || { echo 'FAIL: no SEE ALSO'; exit 1; }; echo ok"
                   _ ${FIRN_MAN_PAGE})
  set_tests_properties(cli_man_page PROPERTIES TIMEOUT 60 PASS_REGULAR_EXPRESSION "^ok" FAIL_REGULAR_EXPRESSION "FAIL")
endif()

# `firn check --out DIR` names every series a run would write in DIR (the bonds' too).
add_test(NAME cli_check_lists_series_in_out
         COMMAND $<TARGET_FILE:firn> check ${PROJECT_SOURCE_DIR}/scenes/unconfined_compression.lua --set fidelity=smoke
                 --out ${CMAKE_CURRENT_BINARY_DIR}/check_out)
set_tests_properties(cli_check_lists_series_in_out PROPERTIES TIMEOUT 120
                     PASS_REGULAR_EXPRESSION "output: [^\n]*check_out/particles.pvd [^\n]*, bonds.pvd \\(broken")

# Every shipped scene passes `firn check` at its defaults (the set-up, the plan of its runs, nothing
# stepped). A scene that follows its own stages by simulated results (direct_shear.lua,
# shear_cell.lua) must stop waiting for them when nothing is stepped. heap_measure.lua needs a packing
# file, and says so.
file(GLOB FIRN_SHIPPED_SCENES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenes/*.lua)
foreach(scene ${FIRN_SHIPPED_SCENES})
  get_filename_component(name ${scene} NAME_WE)
  add_test(NAME cli_check_scene_${name} COMMAND $<TARGET_FILE:firn> check ${scene}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  if(name STREQUAL "heap_measure")
    set_tests_properties(cli_check_scene_${name} PROPERTIES TIMEOUT 120
                         PASS_REGULAR_EXPRESSION "heap_measure.lua:[0-9]+: give the heap's CSV file: --set packing=FILE")
  else()
    set_tests_properties(cli_check_scene_${name} PROPERTIES TIMEOUT 300 PASS_REGULAR_EXPRESSION "check: ok, ")
  endif()
endforeach()
