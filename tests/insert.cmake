# Built-in insertion from a scene (tests/scenes/insert.lua): a pour at a mass rate up to a count,
# the record following it, and the refusals at the scene's line.
set(FIRN_INSERT_SCENE ${CMAKE_CURRENT_SOURCE_DIR}/scenes/insert.lua)
set(FIRN_INSERT_OUT ${CMAKE_CURRENT_BINARY_DIR}/insert_out)
add_test(NAME insert_pour_reaches_count
         COMMAND sh -c "\"$<TARGET_FILE:firn>\" run \"${FIRN_INSERT_SCENE}\" --threads 1 --overwrite --out '${FIRN_INSERT_OUT}' && cat '${FIRN_INSERT_OUT}/pour.csv'")
# 2 g/s of 1 mm ice spheres is 4165.45 a second, 8 an event of 2 ms: 49 by 10 ms (six events), then 150.
set_tests_properties(insert_pour_reaches_count PROPERTIES TIMEOUT 120 ENVIRONMENT "OMP_WAIT_POLICY=passive"
  PASS_REGULAR_EXPRESSION "result inserted = 150 -[^\n]*\nresult particles = 150 -\ntime_s,particles\n0,0\n0.0099[0-9]*,49\n")
foreach(case both small)
  add_test(NAME insert_refuses_${case}
           COMMAND sh -c "\"$<TARGET_FILE:firn>\" run \"${FIRN_INSERT_SCENE}\" --set case=${case} --threads 1 --overwrite --out '${FIRN_INSERT_OUT}_${case}' 2>&1; echo \"status $?\"")
  set_tests_properties(insert_refuses_${case} PROPERTIES TIMEOUT 60)
endforeach()
set_tests_properties(insert_refuses_both PROPERTIES PASS_REGULAR_EXPRESSION
  "insert.lua:14: sim:insert: give key 'rate' \\(spheres/s\\) or key 'mass_rate' \\(kg/s\\), not both\nstatus 1")
set_tests_properties(insert_refuses_small PROPERTIES PASS_REGULAR_EXPRESSION
  "insert.lua:14: sim:insert: insertion 'hopper': 8.3309 spheres an event [^\n]* holds at a solid fraction of 0.3 \\(4\\): enlarge the region[^\n]*\nstatus 1")
