# Runs EXE with ARGS (a ;-list) and checks its exit code (EXPECT_RC) and
# that stdout+stderr match EXPECT_REGEX. A crash (signal) never matches a
# numeric exit code, so "exits 1, no crash" is checked exactly.
execute_process(COMMAND ${EXE} ${ARGS}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
set(all "${out}${err}")
if(NOT "${rc}" STREQUAL "${EXPECT_RC}")
  message(FATAL_ERROR "emask-hw ${ARGS}: exit '${rc}', expected ${EXPECT_RC}\n${all}")
endif()
if(NOT all MATCHES "${EXPECT_REGEX}")
  message(FATAL_ERROR "emask-hw ${ARGS}: output does not match '${EXPECT_REGEX}':\n${all}")
endif()
message(STATUS "emask-hw ${ARGS}: exit ${rc}: ${all}")
