# The domain and sinks from a scene (tests/scenes/domain.lua): a periodic strip drained by a
# removing floor and a sink, with the counts in the results and the record; and the errors,
# each naming the scene's line.
set(FIRN_DOMAIN_SCENE ${CMAKE_CURRENT_SOURCE_DIR}/scenes/domain.lua)
set(FIRN_DOMAIN_OUT ${CMAKE_CURRENT_BINARY_DIR}/domain_out)
add_test(NAME domain_strip_drains
         COMMAND sh -c "\"$<TARGET_FILE:firn>\" run \"${FIRN_DOMAIN_SCENE}\" --threads 1 --overwrite --out '${FIRN_DOMAIN_OUT}' && cat '${FIRN_DOMAIN_OUT}/drain.csv'")
# 180 spheres: what is left plus what was removed, the pit's share of it, and the record's column.
set_tests_properties(domain_strip_drains PROPERTIES TIMEOUT 120 PASS_REGULAR_EXPRESSION
  "firn: domain x periodic \\[0, 0.0063\\] m, y periodic \\[0, 0.0063\\] m, z remove \\[0, 0.02\\] m\n.*result particles = 18 -\nresult removed = 162 -\nresult removed_by_pit = 90 -\ntime_s,particles,removed,bonds_intact\n0,180,0,504\n.*,18,162,")
foreach(case outside narrow across one_face)
  add_test(NAME domain_refuses_${case}
           COMMAND sh -c "\"$<TARGET_FILE:firn>\" run \"${FIRN_DOMAIN_SCENE}\" --set case=${case} --threads 1 --overwrite --out '${FIRN_DOMAIN_OUT}_${case}' 2>&1; echo \"status $?\"")
  set_tests_properties(domain_refuses_${case} PROPERTIES TIMEOUT 60)
endforeach()
set_tests_properties(domain_refuses_outside PROPERTIES PASS_REGULAR_EXPRESSION
  "domain.lua:37: sim:run: 1 particle added outside the domain [^\n]*; the first: particle 181 at \\(0.003, 0.003, 0.021\\) m, beyond its z max face[^\n]*\nstatus 1")
set_tests_properties(domain_refuses_narrow PROPERTIES PASS_REGULAR_EXPRESSION
  "domain.lua:33: sim:bond: the periodic x axis is 0.0025 m long, less than 3 times[^\n]*widen the domain\nstatus 1")
set_tests_properties(domain_refuses_across PROPERTIES PASS_REGULAR_EXPRESSION
  "domain.lua:37: sim:run: wall 'side' faces across the periodic x axis[^\n]*\nstatus 1")
set_tests_properties(domain_refuses_one_face PROPERTIES PASS_REGULAR_EXPRESSION
  "domain.lua:14: firn.simulation: key 'x': unknown value 'periodic/open'[^\n]*\nstatus 1")
# A layer packed periodic across x and y, bonded across the faces too: the bonds per particle are
# the packing's coordination (both count neighbours between nearest images).
add_test(NAME domain_periodic_pack_bonds_across
         COMMAND "$<TARGET_FILE:firn>" run "${FIRN_DOMAIN_SCENE}" --set case=pack --threads 1 --overwrite --out "${FIRN_DOMAIN_OUT}_pack")
set_tests_properties(domain_periodic_pack_bonds_across PROPERTIES TIMEOUT 120 PASS_REGULAR_EXPRESSION
  "coordination 6.54 \\(settled, periodic\\)\nbond: 422 bonds among 129 particles \\(6.54 per particle\\)")
