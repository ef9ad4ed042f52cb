# ParaView itself reads the series Firn writes and renders them: the default scene's
# particles, a bonded scene's bonds and particles, a tool, every series of the three
# applications, and scripts/render.py on a run. Fixtures: short runs write the series first.
find_program(PVPYTHON pvpython)
find_program(XVFB Xvfb)
if(NOT (PVPYTHON AND XVFB))
  message(STATUS "pvpython or Xvfb not found: the ParaView tests are left out")
endif()

# firn_paraview_check(NAME FIXTURE PVD POINTS ARRAYS): scripts/paraview_check.py on PVD under
# an Xvfb of its own (scripts/xvfb_retry.sh starts it on a free display and stops it). One X
# test runs at a time (RESOURCE_LOCK x_display): pvpython renders slowly under load.
# A pass expression makes ctest ignore the exit status, so it also asks for the rendered PNG (a
# pvpython that aborts on the X display prints the points but no "png bytes"), and the script's
# "error: ..." lines (wrong count, missing array) fail it.
function(firn_paraview_check name fixture pvd points arrays)
  if(NOT (PVPYTHON AND XVFB))
    return()
  endif()
  get_filename_component(dir ${pvd} DIRECTORY)
  get_filename_component(stem ${pvd} NAME_WE)
  add_test(NAME ${name}
           COMMAND ${CMAKE_COMMAND} -E env XVFB=${XVFB} sh ${CMAKE_CURRENT_SOURCE_DIR}/scripts/xvfb_retry.sh
                   ${PVPYTHON} ${PROJECT_SOURCE_DIR}/scripts/paraview_check.py
                   ${pvd} ${points} ${arrays} ${dir}/${stem}.png)
  set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED ${fixture} TIMEOUT 180 RESOURCE_LOCK x_display
                       PASS_REGULAR_EXPRESSION "points: ${points}\n.*png bytes: [1-9]" FAIL_REGULAR_EXPRESSION "error:")
endfunction()

# The runs give --overwrite: they write again into the folders an earlier ctest left.
# The default scene: 1000 spheres (the 10 x 10 x 10 lattice of scenes/default.lua).
set(FIRN_DEFAULT_OUT ${CMAKE_CURRENT_BINARY_DIR}/default_out)
add_test(NAME default_scene_short
         COMMAND $<TARGET_FILE:firn> run ${PROJECT_SOURCE_DIR}/scenes/default.lua --set time=2e-3 --threads 1
                 --out ${FIRN_DEFAULT_OUT} --overwrite
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(default_scene_short PROPERTIES FIXTURES_SETUP firn_default_out TIMEOUT 300
                     PASS_REGULAR_EXPRESSION "result floor_force_over_weight = ")
firn_paraview_check(paraview_reads_default_scene firn_default_out ${FIRN_DEFAULT_OUT}/particles.pvd 1000
                    id,radius,velocity,angular_velocity,force)

# Bonds: a crushed bonded sample writes a bond series that ParaView reads as lines.
set(FIRN_BONDED_OUT ${CMAKE_CURRENT_BINARY_DIR}/bonded_out)
add_test(NAME bonded_scene_short
         COMMAND $<TARGET_FILE:firn> run ${CMAKE_CURRENT_SOURCE_DIR}/scenes/bonded.lua --threads 1 --out ${FIRN_BONDED_OUT} --overwrite
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(bonded_scene_short PROPERTIES FIXTURES_SETUP firn_bonded_out TIMEOUT 300
                     PASS_REGULAR_EXPRESSION "bond: 733 bonds.*time step [0-9.e+-]+ s = 0.5 x critical [0-9.e+-]+ s .limited by bond.")
firn_paraview_check(paraview_reads_bonds firn_bonded_out ${FIRN_BONDED_OUT}/bonds.pvd 1466
                    broken,break_time,stress_ratio,normal_force,shear_force)
firn_paraview_check(paraview_reads_bonded_particles firn_bonded_out ${FIRN_BONDED_OUT}/particles.pvd 262
                    id,radius,intact_bonds)
# Its floor and plate as two rectangles (walls.pvd).
firn_paraview_check(paraview_reads_walls firn_bonded_out ${FIRN_BONDED_OUT}/walls.pvd 8 wall,force)

# Tools: a plate pressing a bed writes a tool series that ParaView reads as a surface.
set(FIRN_TOOL_OUT ${CMAKE_CURRENT_BINARY_DIR}/tool_out)
add_test(NAME tool_scene_short
         COMMAND $<TARGET_FILE:firn> run ${CMAKE_CURRENT_SOURCE_DIR}/scenes/tool_press.lua --threads 1 --out ${FIRN_TOOL_OUT} --overwrite
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(tool_scene_short PROPERTIES FIXTURES_SETUP firn_tool_out TIMEOUT 300
                     PASS_REGULAR_EXPRESSION "tool 'plate': .*2 triangles")
firn_paraview_check(paraview_reads_tool firn_tool_out ${FIRN_TOOL_OUT}/tool_plate.pvd 4 force,pressure)

# scripts/render.py renders a run's particles, bonds and tools as PNG frames.
if(PVPYTHON AND XVFB)
  add_test(NAME paraview_renders_run
           COMMAND ${CMAKE_COMMAND} -E env XVFB=${XVFB} sh ${CMAKE_CURRENT_SOURCE_DIR}/scripts/xvfb_retry.sh
                   ${PVPYTHON} ${PROJECT_SOURCE_DIR}/scripts/render.py ${FIRN_TOOL_OUT}
                   --frames ${CMAKE_CURRENT_BINARY_DIR}/tool_frames --every 3 --size 640x360)
  set_tests_properties(paraview_renders_run PROPERTIES FIXTURES_REQUIRED firn_tool_out TIMEOUT 180 RESOURCE_LOCK x_display
                       PASS_REGULAR_EXPRESSION "frames: [1-9]" FAIL_REGULAR_EXPRESSION "error:")
  # --series: the bonds alone, named by the output frame they show; an unknown series is refused.
  add_test(NAME paraview_renders_bonds_only
           COMMAND ${CMAKE_COMMAND} -E env XVFB=${XVFB} sh ${CMAKE_CURRENT_SOURCE_DIR}/scripts/xvfb_retry.sh
                   ${PVPYTHON} ${PROJECT_SOURCE_DIR}/scripts/render.py ${FIRN_BONDED_OUT}
                   --frames ${CMAKE_CURRENT_BINARY_DIR}/bond_frames --last --series bonds --size 320x240)
  set_tests_properties(paraview_renders_bonds_only PROPERTIES FIXTURES_REQUIRED firn_bonded_out TIMEOUT 180
                       RESOURCE_LOCK x_display PASS_REGULAR_EXPRESSION "frames: 1\n" FAIL_REGULAR_EXPRESSION "error:")
  add_test(NAME paraview_render_refuses_unknown_series
           COMMAND ${CMAKE_COMMAND} -E env XVFB=${XVFB} sh ${CMAKE_CURRENT_SOURCE_DIR}/scripts/xvfb_retry.sh
                   ${PVPYTHON} ${PROJECT_SOURCE_DIR}/scripts/render.py ${FIRN_BONDED_OUT} --series bonds,wals)
  set_tests_properties(paraview_render_refuses_unknown_series PROPERTIES FIXTURES_REQUIRED firn_bonded_out TIMEOUT 180
                       RESOURCE_LOCK x_display PASS_REGULAR_EXPRESSION "error: --series: unknown series wals")
endif()

# Every series the applications (tests/applications.cmake) write at smoke fidelity: point counts
# (particles; bonds as two points each; the tool's mesh vertices) and arrays.
foreach(app "plow|plow|629|1755|1066" "tyre|tyre|602|1660|3162" "custom_tool|tool|500|1382|8")
  string(REPLACE "|" ";" fields "${app}")
  list(GET fields 0 scene)
  list(GET fields 1 tool)
  list(GET fields 2 particles)
  list(GET fields 3 bonds)
  list(GET fields 4 vertices)
  math(EXPR bond_points "2 * ${bonds}")
  set(dir ${CMAKE_CURRENT_BINARY_DIR}/scene_${scene}_smoke)
  set_tests_properties(scene_${scene}_smoke PROPERTIES FIXTURES_SETUP firn_${scene}_out)
  firn_paraview_check(paraview_reads_${scene}_particles firn_${scene}_out ${dir}/particles.pvd ${particles}
                      id,radius,velocity,intact_bonds)
  firn_paraview_check(paraview_reads_${scene}_bonds firn_${scene}_out ${dir}/bonds.pvd ${bond_points}
                      broken,break_time,stress_ratio)
  firn_paraview_check(paraview_reads_${scene}_tool_${tool} firn_${scene}_out ${dir}/tool_${tool}.pvd ${vertices}
                      force,pressure)
endforeach()
