# Tests: GoogleTest unit tests, fuzzers, benchmarks (and later HIL suites).
# Labels: unit, fuzz, bench, lint, cli, hil, kernel (docs/testing.md).
find_package(GTest REQUIRED)
include(GoogleTest)

# The fuzzers are built in every configuration: as libFuzzer binaries in the
# fuzz preset, as corpus replayers elsewhere.
add_subdirectory(fuzz)

if(EMASK_FUZZ)
  return()  # a fuzz build registers nothing but the fuzzers
endif()

# support/ holds shared test helpers (synthetic images, ground truth).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/support/CMakeLists.txt)
  add_subdirectory(support)
endif()
add_subdirectory(protocol)
add_subdirectory(drivers)
add_subdirectory(firmware)
add_subdirectory(tracker)
add_subdirectory(host)
add_subdirectory(tools)
add_subdirectory(sim)
add_subdirectory(bench)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/e2e/CMakeLists.txt)
  add_subdirectory(e2e)  # the HIL scenario suite, host CLI included (issue 8)
endif()
add_subdirectory(kernel)  # real kernel drivers in a QEMU guest (issue 9)
add_subdirectory(lint)
