# emask_daemon_hid: the HID service thread of emaskd (docs/firmware-hid-service.md).
find_package(Threads REQUIRED)

add_library(emask_daemon_hid STATIC
  command_intake.cpp
  frame_report_ring.cpp
  hid_service.cpp
  hid_service_loop.cpp)
target_link_libraries(emask_daemon_hid
  PUBLIC emask_daemon_common emask_drivers_hid emask_protocol_hid Threads::Threads
  PRIVATE emask_warnings)
