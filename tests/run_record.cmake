# A run's record (run.json) and log (log.txt), and output folders that do not mix runs
# (docs/output.md): tests/scripts/run_record_check.sh.
add_test(NAME run_record_and_folders
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/run_record_check.sh $<TARGET_FILE:firn>
                 ${CMAKE_CURRENT_SOURCE_DIR}/scenes ${CMAKE_CURRENT_BINARY_DIR}/run_record)
set_tests_properties(run_record_and_folders PROPERTIES TIMEOUT 300 PASS_REGULAR_EXPRESSION "^ok: |\nok: "
                     FAIL_REGULAR_EXPRESSION "FAIL:" ENVIRONMENT "OMP_WAIT_POLICY=passive")
