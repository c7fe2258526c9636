// OUT/live-summary.json of a live session (the keys of the issue 8
// contract): frame counts, link and device drop counters, rate, duration,
// the device session and the three latency summaries.
#pragma once

#include <cstdint>
#include <string>

#include "emask/drivers/status.hpp"
#include "live/live_feed.hpp"

namespace emask::host::live {

struct LiveSummary {
    std::uint64_t frames = 0;  // complete frames received
    // Rows in tracks.csv / latency.csv: every frame received from the first
    // one with spots on (the neutral pose counts from there) while recording.
    std::uint64_t frames_recorded = 0;
    std::uint64_t frames_before_spots = 0;  // received before any spot was found (auto seeding)
    std::uint64_t frames_skipped = 0;       // frames missing in frame_seq gaps
    std::uint64_t frame_seq_gaps = 0;       // gaps
    std::uint64_t frames_incomplete = 0;    // a part missing on the link
    std::uint64_t device_dropped = 0;       // Status.dropped_frame_count, during the session
    std::uint64_t undelivered = 0;          // Status.undelivered_report_count, during the session
    double rate_hz = 0;                     // frames / (last − first mid-exposure) · (frames − 1)
    double duration_s = 0;                  // start-tracking acknowledged → stop sent
    std::uint64_t spots_max = 0;
    std::uint32_t session_id = 0;
    bool session_complete = false;
    LatencySummary exposure_to_received;
    LatencySummary exposure_to_warped;
    LatencySummary received_to_warped;
    std::string device;
};

// The JSON text (2-space indented, one trailing newline).
std::string format_summary(const LiveSummary& summary);

// Writes format_summary to path. Errors: kIo naming the path.
drivers::Status write_summary(const std::string& path, const LiveSummary& summary);

}  // namespace emask::host::live
