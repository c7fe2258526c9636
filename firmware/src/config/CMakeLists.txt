# emask_firmware_config: board files (boards/<board>/board.toml) read into a
# typed BoardConfig, checked, described and written as JSON
# (docs/firmware-config.md). Device side: no OpenCV.
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(nlohmann_json REQUIRED)

add_library(emask_firmware_config STATIC
  board_config.cpp
  board_config_json.cpp
  describe.cpp
  expand_env.cpp
  resolve.cpp
  toml_reader.cpp
  validate.cpp)
target_include_directories(emask_firmware_config PUBLIC ${PROJECT_SOURCE_DIR}/firmware/include)
target_link_libraries(emask_firmware_config
  PUBLIC emask_drivers_base emask_drivers_camera emask_drivers_gpio emask_drivers_modbus emask_drivers_can
         emask_drivers_hid nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::TOMLPP emask_warnings)
