# emask_daemon_core: the control loop and the safety supervisor; emaskd itself.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
find_package(CLI11 REQUIRED)
add_library(emask_daemon_core STATIC
  daemon.cpp
  daemon_commands.cpp
  daemon_safety.cpp
  daemon_scan.cpp
  daemon_session.cpp
  daemon_tracking.cpp
  device_check.cpp
  safety_lines.cpp
  turntable_worker.cpp)
target_link_libraries(emask_daemon_core
  PUBLIC emask_daemon_common emask_daemon_state emask_daemon_hid emask_daemon_storage
         emask_daemon_pipeline emask_daemon_light emask_firmware_config emask_firmware_store
         emask::drivers PkgConfig::SYSTEMD
  PRIVATE emask_warnings)

add_executable(emaskd main.cpp)
target_compile_definitions(emaskd PRIVATE EMASK_VERSION="${PROJECT_VERSION}")
target_link_libraries(emaskd PRIVATE emask_daemon_core CLI11::CLI11 emask_warnings)
