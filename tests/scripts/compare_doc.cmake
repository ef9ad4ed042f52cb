# Runs `firn doc` into a file and compares it with the committed docs/scenes.md;
# fails with a message naming the fix when they differ.
# cmake -DFIRN_EXE=... -DDOC=.../docs/scenes.md -DOUT=.../scenes.md -P compare_doc.cmake
foreach(var FIRN_EXE DOC OUT)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "compare_doc.cmake: -D${var}=... is missing")
  endif()
endforeach()

get_filename_component(out_dir ${OUT} DIRECTORY)
file(MAKE_DIRECTORY ${out_dir})
execute_process(COMMAND ${FIRN_EXE} doc OUTPUT_FILE ${OUT} ERROR_VARIABLE err RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "`firn doc` failed (${rc}):\n${err}")
endif()

execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${OUT} ${DOC} RESULT_VARIABLE differs)
if(NOT differs EQUAL 0)
  set(detail "")
  find_program(FIRN_DIFF diff)
  if(FIRN_DIFF)
    execute_process(COMMAND ${FIRN_DIFF} -u ${DOC} ${OUT} OUTPUT_VARIABLE detail)
    string(LENGTH "${detail}" length)
    if(length GREATER 4000)
      string(SUBSTRING "${detail}" 0 4000 detail)
      set(detail "${detail}\n...")
    endif()
  endif()
  # Plain message(): printed as it is (FATAL_ERROR would rewrap the line and space out the diff).
  message("docs/scenes.md differs from `firn doc`: regenerate it with build/bin/firn doc > docs/scenes.md\n"
          "(compared ${DOC} with ${OUT})\n${detail}")
  message(FATAL_ERROR "docs/scenes.md is not current")
endif()
message("docs/scenes.md is the output of `firn doc`")
