# live_bench: the host live path per frame (64 spots, 1024-byte reports:
# encode → fake HidEndpoint → DeviceClient::pump_one → warp stage) against
# the bare decode, the dense warp and the snapshot copy in the same run.
# Real figures: docs/host-live.md.
if(NOT TARGET emask_host_live OR NOT TARGET emask_host_device)
  return()
endif()
find_package(benchmark REQUIRED)
add_executable(live_bench ${CMAKE_CURRENT_LIST_DIR}/live_bench.cpp)
target_link_libraries(live_bench PRIVATE emask_host_live emask_host_device benchmark::benchmark emask_warnings)

# Smoke run: proves the binary works, its numbers mean nothing.
add_test(NAME live_bench COMMAND live_bench --benchmark_min_time=0.01)
set_tests_properties(live_bench PROPERTIES LABELS bench TIMEOUT 600)
