# The simulator socket formats (docs/protocol-sim.md). One test binary per format.
emask_add_gtest(protocol_sim_hello_test SOURCES hello_test.cpp LIBS emask_protocol_sim)
