# emask_firmware_config: board files (docs/firmware-config.md).
emask_add_gtest(emask_firmware_config_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/board_config_test.cpp
  LIBS emask_firmware_config)
target_compile_definitions(emask_firmware_config_test PRIVATE EMASK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# boards/sim/board.toml read by emaskd's reader and by emask-sim's must agree.
# emask_sim_app is defined in tests/sim (added after this folder); the target
# name is resolved at generate time.
emask_add_gtest(emask_firmware_config_sim_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/sim_board_match_test.cpp
  LIBS emask_firmware_config emask_sim_app)
target_compile_definitions(emask_firmware_config_sim_test PRIVATE EMASK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
