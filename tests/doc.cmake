# docs/scenes.md is the output of `firn doc` (generated from app/scene/schema.hpp);
# this fails when the schema changed and the file was not regenerated.
add_test(NAME docs_scenes_md_is_current
         COMMAND ${CMAKE_COMMAND} -DFIRN_EXE=$<TARGET_FILE:firn> -DDOC=${PROJECT_SOURCE_DIR}/docs/scenes.md
                 -DOUT=${CMAKE_CURRENT_BINARY_DIR}/doc/scenes.md -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/compare_doc.cmake)
set_tests_properties(docs_scenes_md_is_current PROPERTIES TIMEOUT 60 ENVIRONMENT "OMP_WAIT_POLICY=passive")

# `firn doc` exits 0 and prints the reference; its help names what it does.
add_test(NAME cli_doc_ok COMMAND sh -c "\"$<TARGET_FILE:firn>\" doc > /dev/null; test $? -eq 0")
set_tests_properties(cli_doc_ok PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=passive")
add_test(NAME cli_doc_prints_reference COMMAND $<TARGET_FILE:firn> doc)
set_tests_properties(cli_doc_prints_reference PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=passive"
                     PASS_REGULAR_EXPRESSION "^# Scene reference\n.*## `firn\\.material`\n.*## `sim:run`\n")
add_test(NAME cli_doc_help COMMAND $<TARGET_FILE:firn> doc --help)
set_tests_properties(cli_doc_help PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=passive"
                     PASS_REGULAR_EXPRESSION "Print the scene reference \\(Markdown\\) generated from the schema")
