# Hardening (issue 29): malformed meshes, damaged checkpoints and changed inputs, SIGTERM and
# an endless Lua loop, a plugin whose create() returns NULL, bad command-line values.
# Each case is a part of tests/scripts/hardening_check.sh, which writes the files it needs.

# A broken plugin (create() returns NULL), in a folder of its own: not among the real ones.
add_library(firn_null_law MODULE ${CMAKE_CURRENT_SOURCE_DIR}/plugins/null_law.cpp)
target_link_libraries(firn_null_law PRIVATE firn_solver)
set_target_properties(firn_null_law PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY
                      ${CMAKE_CURRENT_BINARY_DIR}/null_plugin)

foreach(case mesh damaged_checkpoint changed_input lua_loop plugin usage limits journal)
  add_test(NAME hardening_${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/hardening_check.sh $<TARGET_FILE:firn>
                   ${CMAKE_CURRENT_BINARY_DIR}/hardening_${case} ${case} ${CMAKE_CURRENT_BINARY_DIR}/null_plugin)
  set_tests_properties(hardening_${case} PROPERTIES TIMEOUT 300 PASS_REGULAR_EXPRESSION "^ok: |\nok: "
                       FAIL_REGULAR_EXPRESSION "FAIL:")
endforeach()
add_dependencies(firn_tests firn_null_law)
