# Runs a scene at smoke fidelity and checks what it wrote and printed:
# cmake -DFIRN=... -DSCENE=... -DOUT=... [-DRESULT=name -DUNIT=kPa -DLOW=0.1 -DHIGH=2000 -DFILES=a,b]
#       -P scene_smoke.cmake
# RESULT (default compressive_strength, in UNIT) must be printed and lie in (LOW, HIGH);
# FILES (default: the scene's CSV and the particle and bond series) must exist.
if(NOT RESULT)
  set(RESULT compressive_strength)
  set(UNIT kPa)
  set(LOW 0.1)
  set(HIGH 2000)  # above zero, below the 2 MPa strength of the bonds themselves
endif()
get_filename_component(stem ${SCENE} NAME_WE)
if(FILES)
  string(REPLACE "," ";" FILES "${FILES}")
else()
  set(FILES ${stem}.csv particles.pvd bonds.pvd particles_000000.vtp bonds_000000.vtp)
endif()
file(REMOVE_RECURSE ${OUT})
execute_process(COMMAND ${FIRN} run ${SCENE} --set fidelity=smoke --threads 1 --out ${OUT}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the scene failed (${rc}):\n${out}\n${err}")
endif()
foreach(f ${FILES})
  if(NOT EXISTS ${OUT}/${f})
    message(FATAL_ERROR "the scene did not write ${OUT}/${f}")
  endif()
endforeach()
string(REGEX MATCH "result ${RESULT} = ([0-9.e+-]+) ${UNIT}" found "${out}")
if(NOT found)
  message(FATAL_ERROR "no ${RESULT} result in:\n${out}")
endif()
set(value ${CMAKE_MATCH_1})
if(NOT value GREATER ${LOW} OR NOT value LESS ${HIGH})
  message(FATAL_ERROR "${RESULT} = ${value} ${UNIT} is outside (${LOW}, ${HIGH}) ${UNIT}")
endif()
message("${RESULT} = ${value} ${UNIT}")
