# Runs a scene at smoke fidelity and checks what it wrote and printed:
# cmake -DFIRN=... -DSCENE=... -DOUT=... -P scene_smoke.cmake
file(REMOVE_RECURSE ${OUT})
execute_process(COMMAND ${FIRN} run ${SCENE} --set fidelity=smoke --threads 1 --out ${OUT}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the scene failed (${rc}):\n${out}\n${err}")
endif()
get_filename_component(stem ${SCENE} NAME_WE)
foreach(f ${stem}.csv particles.pvd bonds.pvd particles_000000.vtp bonds_000000.vtp)
  if(NOT EXISTS ${OUT}/${f})
    message(FATAL_ERROR "the scene did not write ${OUT}/${f}")
  endif()
endforeach()
string(REGEX MATCH "result compressive_strength = ([0-9.e+-]+) kPa" found "${out}")
if(NOT found)
  message(FATAL_ERROR "no compressive_strength result in:\n${out}")
endif()
set(strength ${CMAKE_MATCH_1})
# Broad bounds: above zero, below the 2 MPa strength of the bonds themselves.
if(NOT strength GREATER 0.1 OR NOT strength LESS 2000)
  message(FATAL_ERROR "compressive strength ${strength} kPa is outside (0.1, 2000) kPa")
endif()
message("compressive strength ${strength} kPa")
