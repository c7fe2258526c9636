# emask-sim-map: the warp map for the simulated appliance's tracking camera
# (docs/host-live.md), for `emask track --live` tests and the demo.
if(TARGET emask_host_warp)
  add_executable(emask-sim-map sim_map_main.cpp sim_map.cpp)
  target_link_libraries(emask-sim-map PRIVATE emask_sim_tools emask_host_warp CLI11::CLI11 emask_warnings)
  target_compile_definitions(emask-sim-map PRIVATE EMASK_SIM_DATA_DIR="${EMASK_SIM_DATA_DIR}")
endif()
