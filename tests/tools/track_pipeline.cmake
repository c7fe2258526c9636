# generate -> emask track -> score; see CMakeLists.txt.
file(REMOVE_RECURSE ${WORK})
execute_process(COMMAND ${SEQ} --out ${WORK}/frames --frames 40 --spots 24 --width 320 --height 240 --seed 5
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "emask-spot-sequence failed (${rc})")
endif()
execute_process(COMMAND ${EMASK} track --frames ${WORK}/frames/*.png --init ${WORK}/frames/init.csv
                        --out ${WORK}/tracks.csv --overlay ${WORK}/overlay
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "emask track failed (${rc})")
endif()
file(GLOB overlays ${WORK}/overlay/*.png)
list(LENGTH overlays n)
if(NOT n EQUAL 40)
  message(FATAL_ERROR "expected 40 overlay frames, found ${n}")
endif()
execute_process(COMMAND ${EVAL} --tracks ${WORK}/tracks.csv --truth ${WORK}/frames/truth.csv --max-rms 0.1
                RESULT_VARIABLE rc OUTPUT_VARIABLE out)
message(STATUS "${out}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "tracking score out of bounds")
endif()
