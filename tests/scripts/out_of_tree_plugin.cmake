# Installs this build into a scratch prefix, builds plugins/example_out_of_tree (a contact law
# and a bond law) against it with find_package(firn), and runs a scene with each through the
# installed firn (found via FIRN_PLUGIN_PATH).
# cmake -DFIRN_BUILD=... -DFIRN_SOURCE=... -DWORK=... -P out_of_tree_plugin.cmake
file(REMOVE_RECURSE ${WORK})
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  set(out "${out}" PARENT_SCOPE)
endfunction()
run(${CMAKE_COMMAND} --install ${FIRN_BUILD} --prefix ${WORK}/prefix)
run(${CMAKE_COMMAND} -S ${FIRN_SOURCE}/plugins/example_out_of_tree -B ${WORK}/build
    -DCMAKE_PREFIX_PATH=${WORK}/prefix -DCMAKE_BUILD_TYPE=Release)
run(${CMAKE_COMMAND} --build ${WORK}/build)
set(ENV{FIRN_PLUGIN_PATH} ${WORK}/build)
run(${WORK}/prefix/bin/firn info)
if(NOT out MATCHES "example_linear" OR NOT out MATCHES "example_tension_bond" OR NOT out MATCHES "hertz_mindlin")
  message(FATAL_ERROR "firn info does not list the installed and the out-of-tree plugins:\n${out}")
endif()
run(${WORK}/prefix/bin/firn run ${FIRN_SOURCE}/tests/scenes/out_of_tree.lua --out ${WORK}/run --threads 1)
set(contact_out "${out}")
run(${WORK}/prefix/bin/firn run ${FIRN_SOURCE}/tests/scenes/out_of_tree_bond.lua --out ${WORK}/run_bond --threads 1)
message("${contact_out}${out}")
