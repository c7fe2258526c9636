# Whole-world hardware-in-the-loop tests: the firmware's unmodified drivers
# (emask::drivers, exactly as emaskd uses them) against a running emask-sim
# process (SimProcess), checked against the world's own truth files.
find_package(nlohmann_json REQUIRED)

emask_add_gtest(emask_sim_world_test_hil
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/angle_chain_test.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/lights_gate_camera_test.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/inputs_reach_firmware_test.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/faults_reach_drivers_test.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/hid_round_trip_test.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/determinism_test.cpp
  LIBS emask_sim_process emask::drivers emask::protocol nlohmann_json::nlohmann_json
  LABELS hil)
