# emask-sim, the process: configuration, control socket, device wiring.
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)

add_library(emask_sim_app STATIC
  sim_config.cpp
  control_server.cpp
  devices.cpp)
target_include_directories(emask_sim_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(emask_sim_app
  PUBLIC emask_sim_world
  PRIVATE PkgConfig::TOMLPP emask_warnings)

add_executable(emask-sim main.cpp)
target_link_libraries(emask-sim PRIVATE emask_sim_app CLI11::CLI11 nlohmann_json::nlohmann_json emask_warnings)
