# ParaView itself reads the default scene's particle series and renders it.
# Fixture: a short run of scenes/default.lua writes the series first.
set(FIRN_DEFAULT_OUT ${CMAKE_CURRENT_BINARY_DIR}/default_out)
set(FIRN_DEFAULT_PARTICLES 1000)  # the 10 x 10 x 10 lattice of scenes/default.lua

add_test(NAME default_scene_short
         COMMAND $<TARGET_FILE:firn> run ${PROJECT_SOURCE_DIR}/scenes/default.lua --set time=2e-3 --threads 1
                 --out ${FIRN_DEFAULT_OUT}
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(default_scene_short PROPERTIES FIXTURES_SETUP firn_default_out TIMEOUT 300
                     PASS_REGULAR_EXPRESSION "result floor_force_over_weight = ")

find_program(PVPYTHON pvpython)
find_program(XVFB_RUN xvfb-run)
if(PVPYTHON AND XVFB_RUN)
  # Its own display number (-n 87) and one X test at a time (RESOURCE_LOCK x_display):
  # two xvfb-run -a started together pick the same display and one of them aborts.
  add_test(NAME paraview_reads_default_scene
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/scripts/xvfb_retry.sh ${XVFB_RUN} -a -n 87 -s "-screen 0 1280x1024x24" ${PVPYTHON}
                   ${PROJECT_SOURCE_DIR}/scripts/paraview_check.py ${FIRN_DEFAULT_OUT}/particles.pvd
                   ${FIRN_DEFAULT_PARTICLES} id,radius,velocity,angular_velocity,force ${FIRN_DEFAULT_OUT}/default.png)
  # A pass expression makes ctest ignore the exit status, so it also asks for the
  # rendered PNG (a pvpython that aborts on the X display prints the points but no
  # "png bytes"), and the script's "error: ..." lines (wrong count, missing array) fail it.
  set_tests_properties(paraview_reads_default_scene PROPERTIES FIXTURES_REQUIRED firn_default_out TIMEOUT 180 RESOURCE_LOCK x_display
                       PASS_REGULAR_EXPRESSION "points: ${FIRN_DEFAULT_PARTICLES}\n.*png bytes: [1-9]"
                       FAIL_REGULAR_EXPRESSION "error:")
else()
  message(STATUS "pvpython or xvfb-run not found: the ParaView test is left out")
endif()

# Bonds: a crushed bonded sample writes a bond series that ParaView reads as lines.
set(FIRN_BONDED_OUT ${CMAKE_CURRENT_BINARY_DIR}/bonded_out)
add_test(NAME bonded_scene_short
         COMMAND $<TARGET_FILE:firn> run ${CMAKE_CURRENT_SOURCE_DIR}/scenes/bonded.lua --threads 1 --out ${FIRN_BONDED_OUT}
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(bonded_scene_short PROPERTIES FIXTURES_SETUP firn_bonded_out TIMEOUT 300
                     PASS_REGULAR_EXPRESSION "bond: 733 bonds")
if(PVPYTHON AND XVFB_RUN)
  add_test(NAME paraview_reads_bonds
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/scripts/xvfb_retry.sh ${XVFB_RUN} -a -n 88 -s "-screen 0 1280x1024x24" ${PVPYTHON}
                   ${PROJECT_SOURCE_DIR}/scripts/paraview_check.py ${FIRN_BONDED_OUT}/bonds.pvd 1466
                   broken,break_time,stress_ratio,normal_force,shear_force ${FIRN_BONDED_OUT}/bonds.png)
  set_tests_properties(paraview_reads_bonds PROPERTIES FIXTURES_REQUIRED firn_bonded_out TIMEOUT 180 RESOURCE_LOCK x_display
                       PASS_REGULAR_EXPRESSION "points: 1466\n.*png bytes: [1-9]" FAIL_REGULAR_EXPRESSION "error:")
  add_test(NAME paraview_reads_bonded_particles
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/scripts/xvfb_retry.sh ${XVFB_RUN} -a -n 89 -s "-screen 0 1280x1024x24" ${PVPYTHON}
                   ${PROJECT_SOURCE_DIR}/scripts/paraview_check.py ${FIRN_BONDED_OUT}/particles.pvd 262
                   id,radius,intact_bonds ${FIRN_BONDED_OUT}/particles.png)
  set_tests_properties(paraview_reads_bonded_particles PROPERTIES FIXTURES_REQUIRED firn_bonded_out TIMEOUT 180 RESOURCE_LOCK x_display
                       PASS_REGULAR_EXPRESSION "points: 262\n.*png bytes: [1-9]" FAIL_REGULAR_EXPRESSION "error:")
endif()

# Tools: a plate pressing a bed writes a tool series that ParaView reads as a surface.
set(FIRN_TOOL_OUT ${CMAKE_CURRENT_BINARY_DIR}/tool_out)
add_test(NAME tool_scene_short
         COMMAND $<TARGET_FILE:firn> run ${CMAKE_CURRENT_SOURCE_DIR}/scenes/tool_press.lua --threads 1 --out ${FIRN_TOOL_OUT}
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(tool_scene_short PROPERTIES FIXTURES_SETUP firn_tool_out TIMEOUT 300
                     PASS_REGULAR_EXPRESSION "tool 'plate': .*2 triangles")
if(PVPYTHON AND XVFB_RUN)
  add_test(NAME paraview_reads_tool
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/scripts/xvfb_retry.sh ${XVFB_RUN} -a -n 90 -s "-screen 0 1280x1024x24" ${PVPYTHON}
                   ${PROJECT_SOURCE_DIR}/scripts/paraview_check.py ${FIRN_TOOL_OUT}/tool_plate.pvd 4
                   force,pressure ${FIRN_TOOL_OUT}/tool.png)
  set_tests_properties(paraview_reads_tool PROPERTIES FIXTURES_REQUIRED firn_tool_out TIMEOUT 180 RESOURCE_LOCK x_display
                       PASS_REGULAR_EXPRESSION "points: 4\n.*png bytes: [1-9]" FAIL_REGULAR_EXPRESSION "error:")
endif()

# scripts/render.py renders a run's particles, bonds and tools as PNG frames.
if(PVPYTHON AND XVFB_RUN)
  add_test(NAME paraview_renders_run
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/scripts/xvfb_retry.sh ${XVFB_RUN} -a -n 91 -s "-screen 0 1280x1024x24" ${PVPYTHON}
                   ${PROJECT_SOURCE_DIR}/scripts/render.py ${FIRN_TOOL_OUT} --frames ${CMAKE_CURRENT_BINARY_DIR}/tool_frames
                   --every 3 --size 640x360)
  set_tests_properties(paraview_renders_run PROPERTIES FIXTURES_REQUIRED firn_tool_out TIMEOUT 180 RESOURCE_LOCK x_display
                       PASS_REGULAR_EXPRESSION "frames: [1-9]" FAIL_REGULAR_EXPRESSION "error:")
endif()

# Every series the applications write at smoke fidelity, read by ParaView itself: point counts
# (particles; bonds as two points each; the tool's mesh vertices) and arrays.
if(PVPYTHON AND XVFB_RUN)
  set(display 92)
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
    foreach(series "particles|${particles}|id,radius,velocity,intact_bonds" "bonds|${bond_points}|broken,break_time,stress_ratio"
                   "tool_${tool}|${vertices}|force,pressure")
      string(REPLACE "|" ";" s "${series}")
      list(GET s 0 name)
      list(GET s 1 points)
      list(GET s 2 arrays)
      math(EXPR display "${display} + 1")
      add_test(NAME paraview_reads_${scene}_${name}
               COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/scripts/xvfb_retry.sh ${XVFB_RUN} -a -n ${display} -s "-screen 0 1280x1024x24"
                       ${PVPYTHON} ${PROJECT_SOURCE_DIR}/scripts/paraview_check.py ${dir}/${name}.pvd ${points} ${arrays}
                       ${dir}/${name}.png)
      set_tests_properties(paraview_reads_${scene}_${name} PROPERTIES FIXTURES_REQUIRED firn_${scene}_out TIMEOUT 180
                           RESOURCE_LOCK x_display PASS_REGULAR_EXPRESSION "points: ${points}\n.*png bytes: [1-9]"
                           FAIL_REGULAR_EXPRESSION "error:")
    endforeach()
  endforeach()
endif()
