# An out-of-tree plugin built against the installed headers loads and runs.
add_test(NAME out_of_tree_plugin
         COMMAND ${CMAKE_COMMAND} -DFIRN_BUILD=${CMAKE_BINARY_DIR} -DFIRN_SOURCE=${PROJECT_SOURCE_DIR}
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/out_of_tree -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/out_of_tree_plugin.cmake)
set_tests_properties(out_of_tree_plugin PROPERTIES TIMEOUT 300
                     PASS_REGULAR_EXPRESSION "result speed_transfer = (0\\.99[5-9]|1\\.00[0-5]).*result bond_speed_ratio = (0\\.99[0-9]|1\\.00[0-9])")
