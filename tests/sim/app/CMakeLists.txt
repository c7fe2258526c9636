# emask-sim, the process: configuration, control socket, device wiring.
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)

add_library(emask_sim_app STATIC
  sim_config.cpp
  control_server.cpp
  devices.cpp
  cylinder_truth.cpp)
target_include_directories(emask_sim_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(emask_sim_app
  PUBLIC emask_sim_world emask_sim_render
  PRIVATE PkgConfig::TOMLPP emask_sim_can emask_sim_drive emask_sim_gpio emask_sim_light emask_sim_hid
          emask_sim_camera emask_drivers_camera nlohmann_json::nlohmann_json emask_warnings)

add_executable(emask-sim main.cpp)
target_link_libraries(emask-sim PRIVATE emask_sim_app CLI11::CLI11 nlohmann_json::nlohmann_json emask_warnings)

emask_add_gtest(emask_sim_app_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/../test/app/sim_config_test.cpp
  LIBS emask_sim_app)
target_compile_definitions(emask_sim_app_test PRIVATE EMASK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
