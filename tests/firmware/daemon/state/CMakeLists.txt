# Unit tests of emask_daemon_state (docs/firmware-state.md).
emask_add_gtest(daemon_state_test
  SOURCES
    admission_test.cpp
    daemon_state_test.cpp
    light_limits_test.cpp
    strobe_timing_test.cpp
  LIBS emask_daemon_state)
