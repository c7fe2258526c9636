# The device commands (docs/host-cli.md): one file per command group, with
# the options, progress, JSON and Ctrl-C helpers they share.
find_package(nlohmann_json REQUIRED)
target_sources(emask_host PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/device_commands.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/device_options.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/device_progress.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/device_json.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/device_interrupt.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/device_session_wait.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/device_list_command.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/device_status_command.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/device_scan_command.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/device_sessions_command.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/device_control_command.cpp)
target_link_libraries(emask_host PUBLIC emask::drivers nlohmann_json::nlohmann_json)
