# emask_protocol_sim: the byte formats on the simulator's Unix sockets
# (simcan, simgpio, simcam, hidsock). Shared by the drivers' sim backends and
# emask-sim. Documented in docs/protocol-sim.md.
file(GLOB emask_protocol_sim_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(emask_protocol_sim STATIC ${emask_protocol_sim_sources})
target_link_libraries(emask_protocol_sim PUBLIC emask_protocol_core PRIVATE emask_warnings)
set_target_properties(emask_protocol_sim PROPERTIES POSITION_INDEPENDENT_CODE ON)
