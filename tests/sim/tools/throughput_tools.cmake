# Issue 8's throughput measurement (docs/throughput.md): the host end of
# scripts/measure-live when the `emask` at hand has no `track --live`.
if(TARGET emask_host_device)
  find_package(nlohmann_json REQUIRED)
  add_executable(emask-measure-live measure_live_main.cpp)
  target_link_libraries(emask-measure-live
    PRIVATE emask_host_device CLI11::CLI11 nlohmann_json::nlohmann_json emask_warnings)
endif()
