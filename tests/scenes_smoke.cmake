# The paper's experiments at smoke fidelity: each runs, writes its CSV and VTK
# series, and its measured quantity is finite and within broad physical bounds.
set(FIRN_UC_OUT ${CMAKE_CURRENT_BINARY_DIR}/unconfined_compression_smoke)
add_test(NAME scene_unconfined_compression_smoke
         COMMAND ${CMAKE_COMMAND} -DFIRN=$<TARGET_FILE:firn> -DSCENE=${PROJECT_SOURCE_DIR}/scenes/unconfined_compression.lua
                 -DOUT=${FIRN_UC_OUT} -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/scene_smoke.cmake)
set_tests_properties(scene_unconfined_compression_smoke PROPERTIES TIMEOUT 300)

set(FIRN_CC_OUT ${CMAKE_CURRENT_BINARY_DIR}/confined_compression_smoke)
add_test(NAME scene_confined_compression_smoke
         COMMAND ${CMAKE_COMMAND} -DFIRN=$<TARGET_FILE:firn> -DSCENE=${PROJECT_SOURCE_DIR}/scenes/confined_compression.lua
                 -DOUT=${FIRN_CC_OUT} -DRESULT=stress_at_20_percent -DUNIT=kPa -DLOW=0.1 -DHIGH=1e5
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/scene_smoke.cmake)
set_tests_properties(scene_confined_compression_smoke PROPERTIES TIMEOUT 300)

set(FIRN_DS_OUT ${CMAKE_CURRENT_BINARY_DIR}/direct_shear_smoke)
add_test(NAME scene_direct_shear_smoke
         COMMAND ${CMAKE_COMMAND} -DFIRN=$<TARGET_FILE:firn> -DSCENE=${PROJECT_SOURCE_DIR}/scenes/direct_shear.lua
                 -DOUT=${FIRN_DS_OUT} -DRESULT=residual_shear_stress -DUNIT=kPa -DLOW=1 -DHIGH=2000
                 -DFILES=direct_shear.csv,particles.pvd,bonds.pvd,tool_lid.pvd,tool_frame.pvd,tool_lower.pvd
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/scene_smoke.cmake)
set_tests_properties(scene_direct_shear_smoke PROPERTIES TIMEOUT 300)
