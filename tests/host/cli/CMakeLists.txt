# The `emask` device commands (docs/host-cli.md): the real binary run as a
# subprocess, without an appliance (usage errors, none found) and against the
# simulated one (emask-sim + emaskd, label hil).
find_package(nlohmann_json REQUIRED)

add_library(emask_cli_test_run STATIC run_emask.cpp)
target_include_directories(emask_cli_test_run PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(emask_cli_test_run PUBLIC EMASK_BIN="$<TARGET_FILE:emask>")
target_link_libraries(emask_cli_test_run PRIVATE emask_warnings)
add_dependencies(emask_cli_test_run emask)

emask_add_gtest(emask_device_cli_test
  SOURCES device_cli_test.cpp
  LIBS emask_cli_test_run nlohmann_json::nlohmann_json
  LABELS cli)

emask_add_gtest(emask_device_cli_helpers_test
  SOURCES device_cli_helpers_test.cpp
  LIBS emask_host)

if(TARGET emaskd)  # emask-sim (tests/sim) is added later: only a dependency here
  emask_add_gtest(emask_device_cli_hil_test
    SOURCES device_cli_hil_test.cpp
    LIBS emask_cli_test_run emask_daemon_test_support emask::protocol nlohmann_json::nlohmann_json
    LABELS hil
    RUN_SERIAL)
  add_dependencies(emask_device_cli_hil_test emaskd emask-sim)
endif()
