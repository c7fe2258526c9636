# CAN bus (SocketCAN and simcan backends, in-memory test bus) and the CiA 402 turntable
# master on top of it. See docs/drivers.md "CAN bus and turntable".
add_library(emask_drivers_can STATIC
  can_bus.cpp
  can_error.cpp
  can_frame_text.cpp
  memory_can_bus.cpp
  socketcan_bus.cpp
  simcan_bus.cpp
  angle_history.cpp
  turntable_config.cpp
  turntable_master.cpp
  turntable.cpp)
target_link_libraries(emask_drivers_can
  PUBLIC emask_drivers_base emask_protocol_canopen
  PRIVATE emask_warnings)

target_sources(emask-hw PRIVATE
  ${PROJECT_SOURCE_DIR}/drivers/tools/can_command.cpp
  ${PROJECT_SOURCE_DIR}/drivers/tools/turntable_command.cpp)
target_link_libraries(emask-hw PRIVATE emask_drivers_can)
