# emask_daemon_light: the light-controller thread of emaskd
# (docs/firmware-light-worker.md): owns drivers::LightController, feeds its
# watchdog, polls its health, recovers it and runs the control loop's requests.
add_library(emask_daemon_light STATIC
  light_health.cpp
  light_requests.cpp
  light_worker.cpp)
target_link_libraries(emask_daemon_light
  PUBLIC emask_daemon_common emask_drivers_modbus emask_firmware_config emask_protocol_hid
  PRIVATE emask_warnings)
