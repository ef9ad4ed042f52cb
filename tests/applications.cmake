# The application scenes (scenes/plow.lua, tyre.lua, custom_tool.lua) at smoke fidelity: each runs,
# writes its CSV and its particle, bond and tool VTK series, and its results are finite and within
# broad physical bounds (forces > 0 along the push).
#
# This file is both: included by tests/CMakeLists.txt it adds the tests, and run as a script
#   cmake -DFIRN=... -DSCENE=... -DOUT=... -DTOOL=NAME "-DSETS=key=value|..." "-DRESULTS=name:min:max|..." -P applications.cmake
# it runs one scene with --set fidelity=smoke (and SETS) and checks what it wrote and printed:
# the files STEM.csv (with rows), particles.pvd, bonds.pvd, tool_TOOL.pvd and the first frames, and
# each `result NAME = VALUE` of RESULTS, which must be a finite number in (min, max).
if(CMAKE_SCRIPT_MODE_FILE)
  file(REMOVE_RECURSE ${OUT})
  set(sets --set fidelity=smoke)
  if(SETS)
    string(REPLACE "|" ";" set_list "${SETS}")
    foreach(s ${set_list})
      list(APPEND sets --set "${s}")
    endforeach()
  endif()
  execute_process(COMMAND ${FIRN} run ${SCENE} ${sets} --threads 1 --out ${OUT}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "the scene failed (${rc}):\n${out}\n${err}")
  endif()
  get_filename_component(stem ${SCENE} NAME_WE)
  foreach(f ${stem}.csv particles.pvd bonds.pvd tool_${TOOL}.pvd particles_000000.vtp bonds_000000.vtp
            tool_${TOOL}_000000.vtp)
    if(NOT EXISTS ${OUT}/${f})
      file(GLOB written RELATIVE ${OUT} ${OUT}/*.pvd ${OUT}/*.csv)
      message(FATAL_ERROR "the scene did not write ${OUT}/${f} (it wrote: ${written})")
    endif()
  endforeach()
  file(STRINGS ${OUT}/${stem}.csv rows)
  list(LENGTH rows row_count)
  if(row_count LESS 10)
    message(FATAL_ERROR "${stem}.csv has only ${row_count} lines")
  endif()
  string(REPLACE "|" ";" result_list "${RESULTS}")
  foreach(r ${result_list})
    string(REPLACE ":" ";" parts "${r}")
    list(GET parts 0 name)
    list(GET parts 1 low)
    list(GET parts 2 high)
    string(REGEX MATCH "result ${name} = ([^ \n]+)" found "${out}")
    if(NOT found)
      message(FATAL_ERROR "no result ${name} in:\n${out}")
    endif()
    set(value ${CMAKE_MATCH_1})
    if(NOT value MATCHES "^-?[0-9]+(\\.[0-9]*)?([eE][-+]?[0-9]+)?$")
      message(FATAL_ERROR "result ${name} = ${value} is not a finite number")
    endif()
    if(NOT value GREATER low OR NOT value LESS high)
      message(FATAL_ERROR "result ${name} = ${value} is outside (${low}, ${high})")
    endif()
    message("${name} = ${value}")
  endforeach()
  return()
endif()

set(FIRN_APP_SCENES ${PROJECT_SOURCE_DIR}/scenes)

# firn_application_test(NAME SCENE TOOL "SETS" "RESULTS"): SETS and RESULTS as above, "|"-separated.
function(firn_application_test name scene tool sets results)
  add_test(NAME ${name}
           COMMAND ${CMAKE_COMMAND} -DFIRN=$<TARGET_FILE:firn> -DSCENE=${FIRN_APP_SCENES}/${scene}
                   -DOUT=${CMAKE_CURRENT_BINARY_DIR}/${name} -DTOOL=${tool} "-DSETS=${sets}" "-DRESULTS=${results}"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/applications.cmake)
  set_tests_properties(${name} PROPERTIES TIMEOUT 300 ENVIRONMENT "OMP_WAIT_POLICY=passive")
endfunction()

# Bounds: the smoke blade (12 mm wide in 3 mm of snow at 2 m/s) sees about 0.2 N, the snow's
# momentum flux rho v^2 alone gives 0.05 N; the draft over the cut section must stay below the
# 2 MPa of the bonds themselves.
firn_application_test(scene_plow_smoke plow.lua plow ""
  "mean_draft_force:0.005:20|mean_vertical_force:-20:20|mean_side_force:-20:20|draft_per_area:0.1:2000|travelled:0.0099:0.0101")
# The servo holds the load (1.8 N at smoke) on average within a factor 2; the tyre sinks, but not
# through the 4 mm layer; traction and rolling resistance are finite and below the load.
firn_application_test(scene_tyre_smoke tyre.lua tyre ""
  "mean_load:0.9:3.6|mean_sinkage:0:0.004|mean_traction:-3.6:3.6|mean_rolling_resistance:-3.6:3.6|mean_driving_torque:-0.1:0.1|traction_coefficient:-2:2|rolling_resistance_coefficient:-2:2")
# The default plate (wider than the 10 x 10 mm block): the peak below 2 MPa over the block's face.
firn_application_test(scene_custom_tool_smoke custom_tool.lua tool ""
  "peak_force:0.1:200|mean_force:0.01:200|final_displacement:0.0016:0.0018")
# A user's mesh in metres, turned over (a wedge, ridge down), direction as three components.
firn_application_test(scene_custom_tool_wedge_smoke custom_tool.lua tool
  "mesh=${PROJECT_SOURCE_DIR}/tests/data/meshes/ridge.obj|scale=0.1|rotate=180,0,0|direction=0,0,-1"
  "peak_force:0.05:200|mean_force:0.01:200")
# Sideways: a 5 mm cube along +x against the backstop wall.
firn_application_test(scene_custom_tool_sideways_smoke custom_tool.lua tool
  "mesh=${PROJECT_SOURCE_DIR}/tests/data/meshes/box.stl|scale=0.25|direction=+x|velocity=1"
  "peak_force:0.05:200|mean_force:0.01:200")

# Unknown fidelities are refused with a clear message (firn check: nothing is stepped).
foreach(scene plow custom_tool)
  add_test(NAME scene_${scene}_bad_fidelity
           COMMAND $<TARGET_FILE:firn> check ${FIRN_APP_SCENES}/${scene}.lua --set fidelity=papr)
  set_tests_properties(scene_${scene}_bad_fidelity PROPERTIES TIMEOUT 60
                       PASS_REGULAR_EXPRESSION "fidelity must be smoke, fast or paper, got 'papr'")
endforeach()

add_test(NAME scene_tyre_bad_fidelity COMMAND $<TARGET_FILE:firn> check ${FIRN_APP_SCENES}/tyre.lua --set fidelity=papr)
set_tests_properties(scene_tyre_bad_fidelity PROPERTIES TIMEOUT 60
                     PASS_REGULAR_EXPRESSION "fidelity must be smoke, fast, paper or real, got 'papr'")
# The full tyre in coarse grains sets up (firn check: packed, bonded, nothing stepped).
add_test(NAME scene_tyre_real_sets_up COMMAND $<TARGET_FILE:firn> check ${FIRN_APP_SCENES}/tyre.lua --set fidelity=real)
set_tests_properties(scene_tyre_real_sets_up PROPERTIES TIMEOUT 300
                     PASS_REGULAR_EXPRESSION "check: ok, 1 simulation")

# The blade in a periodic strip (scenes/blade.lua) at smoke size: 20 mm grains, 0.1 m of snow,
# 0.1 m of travel. Bounds: the references for this snow lie at a few hundred N/m; the draft must be
# positive, below what crushing the whole cut section at the bonds' 2 MPa would cost, and the snow
# must heap up the face (but not above the blade, 0.35 m high).
firn_application_test(scene_blade_smoke blade.lua blade ""
  "draft_per_width:10:20000|lift_per_width:-20000:0|heap_height:0.05:0.35|mckyes_layer:10:5000|mckyes_heap:10:5000|strip_width:0.079:0.081|travelled:0.0999:0.1001")
add_test(NAME scene_blade_bad_fidelity COMMAND $<TARGET_FILE:firn> check ${FIRN_APP_SCENES}/blade.lua --set fidelity=papr)
set_tests_properties(scene_blade_bad_fidelity PROPERTIES TIMEOUT 60
                     PASS_REGULAR_EXPRESSION "fidelity must be smoke, fast, coarse or fine, got 'papr'")
# A strip narrower than 4 grains, or a layer shallower than 5, is refused with the grain count.
add_test(NAME scene_blade_narrow_strip
         COMMAND $<TARGET_FILE:firn> check ${FIRN_APP_SCENES}/blade.lua --set fidelity=coarse --set width=0.06)
set_tests_properties(scene_blade_narrow_strip PROPERTIES TIMEOUT 60
                     PASS_REGULAR_EXPRESSION "blade.lua:[0-9]+: the strip is 0.06 m wide, 3.0 grains of 0.02 m: it must be 4 grains wide or more")
add_test(NAME scene_blade_shallow_layer
         COMMAND $<TARGET_FILE:firn> check ${FIRN_APP_SCENES}/blade.lua --set fidelity=coarse --set depth=0.08)
set_tests_properties(scene_blade_shallow_layer PROPERTIES TIMEOUT 60
                     PASS_REGULAR_EXPRESSION "the snow is 0.08 m deep, 4.0 grains of 0.02 m: it must be 5 grains deep or more")

# The references' libraries against closed forms, each test scene an error at the first miss:
# lib.earth_pressure (the blade's: Rankine, Coulomb and McKyes's own factors) and lib.terramechanics
# (the real tyre's: Bekker's rigid wheel against the exact n = 1 integral and the parabola limit).
foreach(lib earth_pressure terramechanics)
  add_test(NAME ${lib}_references
           COMMAND $<TARGET_FILE:firn> run ${PROJECT_SOURCE_DIR}/tests/scenes/${lib}.lua --overwrite
                   --out ${CMAKE_CURRENT_BINARY_DIR}/${lib}_out)
  set_tests_properties(${lib}_references PROPERTIES TIMEOUT 60 PASS_REGULAR_EXPRESSION "result checks_passed = 1")
endforeach()

# The periodic shear cell (scenes/shear_cell.lua) at 6 x 4 x 6 grains, sheared by 0.3 of its height:
# it runs, and the residual ratio of shear to normal stress lies between the ice's 0.1 and 1.5
# (a ratio outside means the plates slip or the stresses are mixed up).
add_test(NAME scene_shear_cell_small
         COMMAND $<TARGET_FILE:firn> run ${FIRN_APP_SCENES}/shear_cell.lua --set length=6 --set width=4 --set height=6
                 --set shear=0.3 --threads 1 --overwrite --out ${CMAKE_CURRENT_BINARY_DIR}/shear_cell_small)
set_tests_properties(scene_shear_cell_small PROPERTIES TIMEOUT 300 ENVIRONMENT "OMP_WAIT_POLICY=passive"
  PASS_REGULAR_EXPRESSION "result normal_stress = [1-4]\\.[0-9]+ kPa.*result residual_ratio = (0\\.[1-9]|1\\.[0-4])[0-9]* -")
add_test(NAME scene_shear_cell_bad_length
         COMMAND $<TARGET_FILE:firn> check ${FIRN_APP_SCENES}/shear_cell.lua --set length=6.5)
set_tests_properties(scene_shear_cell_bad_length PROPERTIES TIMEOUT 60
  PASS_REGULAR_EXPRESSION "parameter 'length' is an integer like its default, and '6.5' is not")

# The virtual bevameter (scenes/bevameter.lua) on a thin layer: it runs, the plate's pressure at 2 cm is
# positive and below the bonds' own 2 MPa, and the fitted Bekker exponent is finite and in (0.2, 5).
add_test(NAME scene_bevameter_small
         COMMAND $<TARGET_FILE:firn> run ${FIRN_APP_SCENES}/bevameter.lua --set depth=0.1 --set sinkage=0.03
                 --set width=0.08 --set speed=0.2 --threads 1 --overwrite --out ${CMAKE_CURRENT_BINARY_DIR}/bevameter_small)
set_tests_properties(scene_bevameter_small PROPERTIES TIMEOUT 300 ENVIRONMENT "OMP_WAIT_POLICY=passive"
  PASS_REGULAR_EXPRESSION "result pressure_at_2cm = [0-9]+(\\.[0-9]+)? kPa.*result bekker_n = (0\\.[2-9]|[1-4]\\.)[0-9]* -")
# A plate that does not span the strip is refused, with the width that would.
add_test(NAME scene_bevameter_plate_too_short
         COMMAND $<TARGET_FILE:firn> check ${FIRN_APP_SCENES}/bevameter.lua --set plate=0.08 --set diameter=0.01)
set_tests_properties(scene_bevameter_plate_too_short PROPERTIES TIMEOUT 60
  PASS_REGULAR_EXPRESSION "must span the 0.12 m strip: make it 0.0857 m wide or more")

# The fitting scripts (scripts/fit_mohr_coulomb.py, scripts/fit_bekker.py) on synthetic sweeps with
# known answers. Debian's python3 (with python3-matplotlib, which scripts/setup.sh installs).
find_program(FIRN_SYSTEM_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(FIRN_SYSTEM_PYTHON3)
  add_test(NAME fitting_scripts_known_answers
           COMMAND ${FIRN_SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/fitting_check.py)
  set_tests_properties(fitting_scripts_known_answers PROPERTIES TIMEOUT 120 PASS_REGULAR_EXPRESSION "all fits as expected")
endif()
