# emask_daemon_pipeline: emaskd's per-frame tracking and slit-scan paths and
# the latency recorder (docs/firmware-pipeline.md). Real-time: no allocation,
# locks or I/O per frame; the outside is reached through common/sinks.hpp.
find_package(nlohmann_json REQUIRED)

add_library(emask_daemon_pipeline STATIC
  latency.cpp
  tracking_pipeline.cpp
  scan_pipeline.cpp)
target_link_libraries(emask_daemon_pipeline
  PUBLIC emask_daemon_common emask_tracker emask_firmware_slitscan emask_drivers_camera
         emask_protocol_hid nlohmann_json::nlohmann_json
  PRIVATE emask_warnings)
