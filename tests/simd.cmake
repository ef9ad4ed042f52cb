# The AVX2 and AVX-512 contact, bond and particle loops give the same files as the portable ones, byte for byte
# (tests/scripts/simd_check.sh): a bonded sample under a plate, and a heap on a meshed pedestal.
function(firn_simd_test name scene)
  add_test(NAME simd_same_results_${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/simd_check.sh $<TARGET_FILE:firn>
                   ${PROJECT_SOURCE_DIR}/scenes ${scene} ${CMAKE_CURRENT_BINARY_DIR}/simd_${name} ${ARGN})
  set_tests_properties(simd_same_results_${name} PROPERTIES TIMEOUT 300 PASS_REGULAR_EXPRESSION "ok: "
                       FAIL_REGULAR_EXPRESSION "FAIL:")
endfunction()

firn_simd_test(unconfined_compression unconfined_compression.lua)
firn_simd_test(angle_of_repose angle_of_repose.lua --set count=120)
