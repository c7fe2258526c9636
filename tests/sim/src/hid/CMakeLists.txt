# emask_sim_hid: the virtual USB-HID link behind the hidsock socket
# (docs/sim/hid.md). Its tests run the real hidsock backends of both sides
# (emask_drivers_hid) against a running link: label hil.
add_library(emask_sim_hid STATIC virtual_hid.cpp)
target_link_libraries(emask_sim_hid PUBLIC emask_sim_world emask_protocol_sim PRIVATE emask_warnings)

emask_add_gtest(emask_sim_hid_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/../../test/hid/virtual_hid_test.cpp
  LIBS emask_sim_hid emask_drivers_hid emask_protocol_hid
  LABELS hil)
# The tests open the backend directly (HidSockOptions) from drivers/src/hid.
target_include_directories(emask_sim_hid_test PRIVATE ${PROJECT_SOURCE_DIR}/drivers/src)
