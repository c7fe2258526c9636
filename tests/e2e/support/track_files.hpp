// The tracking files a live run leaves, read back for the checks:
//   OUT/latency.csv           frame_seq,mid_exposure_us,received_us,warped_us (one row per frame warped)
//   OUT/tracks.csv            frame,id,x,y,state,intensity (the `emask track` format; frame = frame_seq)
//   OUT/session/tracks.csv    frame_seq,mid_exposure_us,spot_id,state,x_px,y_px,... (the device's record,
//                             docs/firmware-pipeline.md)
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "emask/drivers/status.hpp"

namespace emask::e2e {

struct LatencyRow {
    std::uint32_t frame_seq = 0;
    std::int64_t mid_exposure_us = 0;  // device CLOCK_MONOTONIC
    std::int64_t received_us = 0;      // host CLOCK_MONOTONIC
    std::int64_t warped_us = 0;
};

// Errors: kNotFound (no file), kProtocol naming the line or the missing column.
drivers::Expected<std::vector<LatencyRow>> read_latency_csv(const std::string& path);

struct TrackedSpot {
    std::uint32_t id = 0;
    std::string state;
    double x_px = 0;
    double y_px = 0;
};

// One frame of a tracks file: its spots by id.
struct TrackedFrame {
    std::int64_t mid_exposure_us = 0;  // the device's file only (0 in the host's)
    std::map<std::uint32_t, TrackedSpot> spots;
};

// frame number -> frame. The host's file (`emask track` format).
drivers::Expected<std::map<std::int64_t, TrackedFrame>> read_host_tracks_csv(const std::string& path);
// frame_seq -> frame. The device's file (session tracks.csv).
drivers::Expected<std::map<std::int64_t, TrackedFrame>> read_device_tracks_csv(const std::string& path);

}  // namespace emask::e2e
