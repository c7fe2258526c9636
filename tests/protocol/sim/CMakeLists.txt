# The simulator socket formats (docs/protocol-sim.md). One test binary per format.
emask_add_gtest(protocol_sim_hello_test SOURCES hello_test.cpp LIBS emask_protocol_sim)
emask_add_gtest(protocol_sim_can_test SOURCES can_wire_test.cpp LIBS emask_protocol_sim)
emask_add_gtest(protocol_sim_camera_test SOURCES camera_wire_test.cpp LIBS emask_protocol_sim)
emask_add_gtest(protocol_sim_gpio_test SOURCES gpio_wire_test.cpp LIBS emask_protocol_sim)
emask_add_gtest(protocol_sim_hid_test SOURCES hid_wire_test.cpp LIBS emask_protocol_sim)
