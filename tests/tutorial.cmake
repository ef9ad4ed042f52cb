# docs/tutorial.md and docs/troubleshooting.md are run, so they cannot drift from what firn does.
# Both scripts work in a scratch stand-in for the repository root under the build folder
# (symbolic links to the source tree's top-level entries, without out/ and build*/), so what
# the commands write lands there, never in the repository; the firn under test comes first on
# PATH ($<TARGET_FILE_DIR:firn>), so the documents' commands say plain `firn`.

# Every ```sh tested block of the tutorial, in order, under bash -e -o pipefail; fails naming
# the first block that failed. Its ParaView block renders under Xvfb: one X test at a time.
add_test(NAME tutorial_commands
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/run_tutorial.sh ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE_DIR:firn> ${CMAKE_CURRENT_BINARY_DIR}/tutorial)
set_tests_properties(tutorial_commands PROPERTIES TIMEOUT 300 RESOURCE_LOCK x_display
                     ENVIRONMENT "OMP_WAIT_POLICY=passive")

# Every ```text message-of=SCENE status=N block of the troubleshooting page: the command in
# the ```sh block before it exits with N and prints every line of the block.
add_test(NAME tutorial_troubleshooting_messages
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_troubleshooting.sh ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE_DIR:firn> ${CMAKE_CURRENT_BINARY_DIR}/troubleshooting)
set_tests_properties(tutorial_troubleshooting_messages PROPERTIES TIMEOUT 120
                     ENVIRONMENT "OMP_WAIT_POLICY=passive")
