# Small tools used by the demo and by people trying the tracker by hand:
# a synthetic sequence generator with ground truth, and a scorer.
find_package(CLI11 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)

add_executable(emask-spot-sequence spot_sequence.cpp)
target_link_libraries(emask-spot-sequence PRIVATE emask_test_support CLI11::CLI11 ${OpenCV_LIBS} emask_warnings)

add_executable(emask-track-eval track_eval.cpp)
target_link_libraries(emask-track-eval PRIVATE CLI11::CLI11 emask_warnings)

# The demo's tracking pipeline end to end: generate a sequence with truth,
# track it with the real `emask track` from operator seeds, and score it.
# Fails on any id swap, any hidden frame not reported lost, or RMS > 0.1 px.
add_test(NAME track_pipeline_end_to_end
  COMMAND ${CMAKE_COMMAND}
    -DSEQ=$<TARGET_FILE:emask-spot-sequence> -DEMASK=$<TARGET_FILE:emask> -DEVAL=$<TARGET_FILE:emask-track-eval>
    -DWORK=${CMAKE_CURRENT_BINARY_DIR}/track_pipeline
    -P ${CMAKE_CURRENT_SOURCE_DIR}/track_pipeline.cmake)
set_tests_properties(track_pipeline_end_to_end PROPERTIES LABELS "unit;cli" TIMEOUT 300)
emask_unit_test_uses(emask-spot-sequence emask emask-track-eval)
