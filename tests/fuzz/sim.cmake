# Simulator socket fuzzer (corpus in corpus/sim_wire/): the first byte picks
# the format (hello, welcome, simcan, simgpio, hidsock, simcam), the rest is
# one record.
emask_add_fuzzer(sim_wire SOURCES ${CMAKE_CURRENT_LIST_DIR}/sim_wire.cpp LIBS emask_protocol_sim)
