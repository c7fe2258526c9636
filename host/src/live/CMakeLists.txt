# Live tracking and warping (issue 8): the warp stage shared by the live
# pipeline and the replay, the latest-wins snapshot hand-over to the viewer,
# the replay feed, and the device-driven live session (`emask track --live`).
find_package(nlohmann_json REQUIRED)
set(live_sources
  snapshot_buffer.cpp
  warp_stage.cpp
  replay_feed.cpp
  latency_stats.cpp
)
# The device-driven part needs the device client (host/src/device).
if(TARGET emask_host_device)
  list(APPEND live_sources live_session.cpp live_recorder.cpp live_summary.cpp)
endif()
add_library(emask_host_live STATIC ${live_sources})
target_include_directories(emask_host_live PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(emask_host_live
  PUBLIC emask_host_warp emask_host_render emask_host_mesh emask_host_modelio emask::drivers
  PRIVATE nlohmann_json::nlohmann_json emask_warnings)
if(TARGET emask_host_device)
  target_link_libraries(emask_host_live PUBLIC emask_host_device)
endif()
find_package(Threads REQUIRED)
target_link_libraries(emask_host_live PUBLIC Threads::Threads)
