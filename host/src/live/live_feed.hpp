// The seam between whatever produces warped heads frame by frame (the live
// pipeline fed by the appliance, or a replay of a recorded tracks.csv) and
// whatever shows them (the `emask view` window). The producer runs on its own
// thread; the viewer's render thread asks for the newest snapshot whenever it
// draws. Latest-wins: a slow viewer skips snapshots, it never slows the
// producer (the producer only copies into a spare buffer under a short lock).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "model/mesh.hpp"

namespace emask::host::live {

// One tracked spot as the camera saw it (docs/protocol.md §1.4 flags).
struct SpotView {
    std::uint32_t id = 0;
    float x_px = 0;  // (0, 0) = centre of the top-left pixel, y down
    float y_px = 0;
    std::uint8_t state = 0;  // 0 tracked, 1 lost, 2 reacquired, 3 predicted
    bool merged = false;
    bool near_edge = false;
};

// Percentiles over the frames warped so far (µs); 0 when there are none.
struct LatencySummary {
    double p50_us = 0;
    double p99_us = 0;
    double max_us = 0;
    std::uint64_t samples = 0;
};

struct FeedStats {
    double frame_rate_hz = 0;  // over the last second of frames received
    // mid-exposure (device clock) → report received / warp done (host
    // clock); meaningful where both share one monotonic clock (the
    // simulated appliance), shown as-is otherwise.
    LatencySummary exposure_to_received;
    LatencySummary exposure_to_warped;
    std::uint64_t frames = 0;             // complete frames received
    std::uint64_t frames_skipped = 0;     // frame_seq gaps (the device or the link lost them)
    std::uint64_t frames_incomplete = 0;  // a part went missing on the link
    std::uint64_t device_dropped = 0;     // Status.dropped_frame_count
    std::uint64_t undelivered = 0;        // Status.undelivered_report_count
    std::string device_state;             // "tracking", "idle", ... ("" for a replay)
    std::string faults;                   // fault_names() of the last Status
    bool recording = false;
    std::string source;  // the device URL or the replayed file
};

struct FeedSnapshot {
    std::uint64_t version = 0;  // grows by one per new snapshot
    std::uint32_t frame_seq = 0;
    std::int64_t mid_exposure_us = 0;  // device CLOCK_MONOTONIC
    std::int64_t warped_us = 0;        // host CLOCK_MONOTONIC when the warp was done
    int camera_width_px = 0;
    int camera_height_px = 0;
    std::vector<SpotView> spots;
    model::Mesh mesh;  // the warped head (triangles fixed after the first snapshot)
    FeedStats stats;
};

class LiveFeed {
public:
    virtual ~LiveFeed() = default;
    // The texture of the head (BGR 8-bit, the model's; fixed for the feed's life).
    virtual const cv::Mat& texture() const = 0;
    // Copies the newest snapshot into `out` if it is newer than
    // `out.version` (reusing out's buffers); false when nothing new.
    virtual bool latest(FeedSnapshot& out) = 0;
    // Record toggle: while on, frames go to the output directory.
    virtual void set_recording(bool on) = 0;
    // The viewer presented the frame `frame_seq` at host CLOCK_MONOTONIC
    // `presented_us` (recorded beside receive and warp times).
    virtual void presented(std::uint32_t frame_seq, std::int64_t presented_us) = 0;
    // False once the producer has ended (device stopped, replay finished,
    // error); `error()` says why when it failed.
    virtual bool running() const = 0;
    virtual std::string error() const = 0;
    // Asks the producer to end (the viewer's window was closed).
    virtual void stop() = 0;
};

}  // namespace emask::host::live
