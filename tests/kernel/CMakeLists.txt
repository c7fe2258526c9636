# The kernel-in-the-loop tier (docs/testing.md): tests/kernel/run-kernel-suite
# boots Debian's stock kernel under qemu-system-x86_64 and runs
# guest/run-suite there, which brings up vcan0, the USB HID gadget on
# dummy_hcd and vivid, and runs emask-kernel-scenarios: the real SocketCAN,
# hidg, hidapi and V4L2 backends, alone and inside the whole appliance.
# CTest label kernel; exit code 77 (a skip) only when qemu cannot run here.
if(NOT (TARGET emask AND TARGET emaskd AND TARGET emask-sim AND TARGET emask_e2e_support
        AND TARGET emask-hid-descriptor AND TARGET emask-hw))
  return()
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)

add_executable(emask-kernel-scenarios
  scenarios/scenarios_main.cpp
  scenarios/kernel_guest.cpp
  scenarios/backends_test.cpp
  scenarios/appliance_test.cpp)
target_include_directories(emask-kernel-scenarios PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/scenarios)
target_link_libraries(emask-kernel-scenarios PRIVATE
  emask_e2e_support emask::drivers emask::protocol PkgConfig::TOMLPP GTest::gtest emask_warnings)
target_compile_definitions(emask-kernel-scenarios PRIVATE
  EMASK_KERNEL_BOARD_FILE="${PROJECT_SOURCE_DIR}/boards/sim-kernel/board.toml")
add_dependencies(emask-kernel-scenarios emask emaskd emask-sim emask-hw emask-hid-descriptor)

file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/suite.env CONTENT
"EMASK_SOURCE_DIR=${PROJECT_SOURCE_DIR}
EMASK_KERNEL_SCENARIOS=$<TARGET_FILE:emask-kernel-scenarios>
EMASK_HID_DESCRIPTOR_TOOL=$<TARGET_FILE:emask-hid-descriptor>
EMASK_HW=$<TARGET_FILE:emask-hw>
")

add_test(NAME kernel_suite
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-kernel-suite
    --suite ${CMAKE_CURRENT_SOURCE_DIR}/guest/run-suite
    --env ${CMAKE_CURRENT_BINARY_DIR}/suite.env
    --out ${CMAKE_CURRENT_BINARY_DIR}/run
    --timeout-s 780)
# Both virtual CPUs take a host core each: nothing else runs beside it.
set_tests_properties(kernel_suite PROPERTIES
  LABELS kernel SKIP_RETURN_CODE 77 TIMEOUT 840 RUN_SERIAL TRUE)
