# emask_daemon_state: emaskd's state machine, command admission, light limits
# and strobe timing (docs/firmware-state.md). Pure: no I/O, no threads.
add_library(emask_daemon_state STATIC
  admission.cpp
  daemon_state.cpp
  light_limits.cpp
  strobe_timing.cpp)
target_link_libraries(emask_daemon_state
  PUBLIC emask_daemon_common emask_firmware_config emask_protocol_hid emask_protocol_modbus
  PRIVATE emask_warnings)
