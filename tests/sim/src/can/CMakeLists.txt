# emask_sim_can: the userspace CAN bus (docs/sim/can.md). Its tests run real
# simcan backends (emask_drivers_can) against a running hub: label hil.
add_library(emask_sim_can STATIC can_hub.cpp can_bus_port.cpp)
target_link_libraries(emask_sim_can PUBLIC emask_sim_world emask_drivers_can emask_protocol_sim PRIVATE emask_warnings)

emask_add_gtest(emask_sim_can_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/../../test/can/can_hub_test.cpp
          ${CMAKE_CURRENT_SOURCE_DIR}/../../test/can/can_bus_port_test.cpp
  LIBS emask_sim_can
  LABELS hil)
