# Scenes are programs: firn check runs them restricted, and firn run --sandbox too
# (tests/scenes/sandbox.lua; docs/scenes.md, "A scene is a program").
set(FIRN_SANDBOX_SCENE ${CMAKE_CURRENT_SOURCE_DIR}/scenes/sandbox.lua)
set(FIRN_SANDBOX_OUT ${CMAKE_CURRENT_BINARY_DIR}/sandbox_out)
foreach(case execute popen loadlib debug binary write_outside)
  add_test(NAME sandbox_check_refuses_${case}
           COMMAND sh -c "\"$<TARGET_FILE:firn>\" check \"${FIRN_SANDBOX_SCENE}\" --set case=${case} 2>&1; echo \"status $?\"")
  set_tests_properties(sandbox_check_refuses_${case} PROPERTIES TIMEOUT 60)
endforeach()
set(refused "is not available: firn check runs a scene without os.execute, io.popen, package.loadlib and the debug library")
set_tests_properties(sandbox_check_refuses_execute PROPERTIES PASS_REGULAR_EXPRESSION
  "sandbox.lua:7: os.execute ${refused}[^\n]*\nstatus 1")
set_tests_properties(sandbox_check_refuses_popen PROPERTIES PASS_REGULAR_EXPRESSION "sandbox.lua:8: io.popen ${refused}")
set_tests_properties(sandbox_check_refuses_loadlib PROPERTIES PASS_REGULAR_EXPRESSION
  "sandbox.lua:9: package.loadlib ${refused}")
set_tests_properties(sandbox_check_refuses_debug PROPERTIES PASS_REGULAR_EXPRESSION "sandbox.lua:10: debug.sethook ${refused}")
set_tests_properties(sandbox_check_refuses_binary PROPERTIES PASS_REGULAR_EXPRESSION
  "load of a binary chunk: attempt to load a binary chunk \\(mode is 't'\\)\nstatus 1")
set_tests_properties(sandbox_check_refuses_write_outside PROPERTIES PASS_REGULAR_EXPRESSION
  "sandbox.lua:12: io.open: '/tmp/firn_sandbox_test_written.txt' is outside the folders a restricted scene may write to [^\n]*\\(firn check\\)\nstatus 1")
# firn check reads anywhere; --sandbox reads only below the scene's, the output and the resources folders.
add_test(NAME sandbox_check_reads
         COMMAND sh -c "\"$<TARGET_FILE:firn>\" check \"${FIRN_SANDBOX_SCENE}\" --set case=outside 2>&1; echo \"status $?\"")
set_tests_properties(sandbox_check_reads PROPERTIES TIMEOUT 60 PASS_REGULAR_EXPRESSION "check: ok[^\n]*\nstatus 0")
add_test(NAME sandbox_run_refuses_reading_outside
         COMMAND sh -c "\"$<TARGET_FILE:firn>\" run --sandbox \"${FIRN_SANDBOX_SCENE}\" --set case=outside --overwrite --out '${FIRN_SANDBOX_OUT}' 2>&1; echo \"status $?\"")
set_tests_properties(sandbox_run_refuses_reading_outside PROPERTIES TIMEOUT 60 PASS_REGULAR_EXPRESSION
  "sandbox.lua:11: io.open: '/etc/passwd' is outside the folders a restricted scene may read [^\n]*\\(firn run --sandbox\\)\nstatus 1")
add_test(NAME sandbox_run_inside
         COMMAND "$<TARGET_FILE:firn>" run --sandbox "${FIRN_SANDBOX_SCENE}" --overwrite --out "${FIRN_SANDBOX_OUT}_inside")
set_tests_properties(sandbox_run_inside PROPERTIES TIMEOUT 60 PASS_REGULAR_EXPRESSION "result clock_ok = 1 -")
