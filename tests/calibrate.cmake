# `firn calibrate` (docs/calibrate.md): tests/scripts/calibrate_check.sh runs one case each, on
# tests/scenes/calibrate_analytic.lua (a result known exactly, with and without seed noise) and
# on the smoke unconfined compression; tests/test_root_finder.cpp tests the root finder itself.
set(FIRN_CALIBRATE_OUT ${CMAKE_CURRENT_BINARY_DIR}/calibrate_out)
foreach(case cubic noisy resume plot out_of_reach not_monotone unknown_result unknown_param bad_target bad_unit
        run_failed no_convergence physical stopped)
  add_test(NAME calibrate_${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/calibrate_check.sh $<TARGET_FILE:firn> ${PROJECT_SOURCE_DIR}
                   ${FIRN_CALIBRATE_OUT} ${case})
  set_tests_properties(calibrate_${case} PROPERTIES TIMEOUT 120 ENVIRONMENT "OMP_WAIT_POLICY=passive"
                       FAIL_REGULAR_EXPRESSION "FAIL: ")
endforeach()
add_test(NAME calibrate_help COMMAND $<TARGET_FILE:firn> calibrate --help)
set_tests_properties(calibrate_help PROPERTIES
                     PASS_REGULAR_EXPRESSION "Find the value of a scene parameter.*--target.*--seeds.*--tolerance.*Exit status: 0 found")
