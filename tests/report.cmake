# The report of a run (docs/output.md, "The report"): `firn run --report` and `firn report OUT`
# write OUT/report.html with scripts/report.py. tests/scripts/report_check.sh checks the page
# against run.json and the CSV records, its plots and its last frame (rendered with pvpython
# under xvfb-run when they are installed), then renders the page in headless Chromium (when
# installed: Debian's chromium) and checks that the screenshot shows the plots; and that a
# folder without a run is refused (exit status 1) naming it. One X test at a time: the render
# takes the x_display lock as the ParaView tests do.
find_program(FIRN_CHROMIUM NAMES chromium chromium-browser)
if(NOT FIRN_CHROMIUM)
  message(STATUS "chromium not found: the report test does not render the page")
  set(FIRN_CHROMIUM "")
endif()
set(FIRN_REPORT_OUT ${CMAKE_CURRENT_BINARY_DIR}/report_out)
foreach(case run missing)
  add_test(NAME report_${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/report_check.sh $<TARGET_FILE:firn> ${PROJECT_SOURCE_DIR}
                   ${FIRN_REPORT_OUT}/${case} ${case} "${FIRN_CHROMIUM}")
  set_tests_properties(report_${case} PROPERTIES TIMEOUT 300 ENVIRONMENT "OMP_WAIT_POLICY=passive"
                       FAIL_REGULAR_EXPRESSION "FAIL")
endforeach()
set_tests_properties(report_run PROPERTIES RESOURCE_LOCK x_display)
