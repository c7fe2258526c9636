# The hardware-in-the-loop scenario suite of issue 8 (docs/testing-e2e.md):
# the real `emask` CLI as a subprocess against a private emask-sim + emaskd
# per test, each scenario with a fault from the simulator's catalogue, and
# the data checked against the simulator's truth and the device's own blobs.
# Label hil, one at a time (the simulator renders on one core).
if(NOT (TARGET emask AND TARGET emaskd AND TARGET emask-sim AND TARGET emask_host_device
        AND TARGET emask_daemon_test_support AND TARGET emask-sim-head AND TARGET emask-sim-performance))
  return()
endif()

find_package(nlohmann_json REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)

add_library(emask_e2e_support STATIC
  support/cli_process.cpp
  support/scenario.cpp
  support/pulled_session.cpp
  support/track_files.cpp
  support/raw_hid_host.cpp
  support/live_inputs.cpp)
target_include_directories(emask_e2e_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(emask_e2e_support
  PUBLIC emask_daemon_test_support emask_host_device emask::protocol nlohmann_json::nlohmann_json GTest::gtest
  PRIVATE emask_warnings)
target_compile_definitions(emask_e2e_support PUBLIC
  EMASK_CLI_BINARY="$<TARGET_FILE:emask>"
  EMASK_SIM_HEAD_BINARY="$<TARGET_FILE:emask-sim-head>"
  EMASK_SIM_PERFORMANCE_BINARY="$<TARGET_FILE:emask-sim-performance>"
  EMASK_E2E_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}")

emask_add_gtest(emask_e2e_test
  SOURCES
    scan_faults_test.cpp
    modbus_faults_test.cpp
    live_faults_test.cpp
    malformed_reports_test.cpp
    live_view_test.cpp
  LIBS emask_e2e_support ${OpenCV_LIBS}
  LABELS hil
  RUN_SERIAL)
target_include_directories(emask_e2e_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
add_dependencies(emask_e2e_test emask emaskd emask-sim emask-sim-head emask-sim-performance)
