# Runs CMD_LINE (arguments joined with '|') and passes when it exits non-zero with output
# (stdout + stderr) matching the regular expression EXPECT. Prints the
# test's SKIP_REGULAR_EXPRESSION when the command needs can0 to be absent
# and this machine has one.
if(CMD_LINE MATCHES "socketcan:can0" AND EXISTS "/sys/class/net/can0")
  message("skipped: this machine has a can0")
  return()
endif()
string(REPLACE "|" ";" CMD_LINE "${CMD_LINE}")
execute_process(COMMAND ${CMD_LINE} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
set(all "${out}${err}")
message("exit ${rc}: ${all}")
if(rc EQUAL 0)
  message(FATAL_ERROR "expected a non-zero exit")
endif()
if(NOT all MATCHES "${EXPECT}")
  message(FATAL_ERROR "output does not match \"${EXPECT}\"")
endif()
