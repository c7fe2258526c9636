// The status panel's text: rate, latency, dropped-frame counters, device
// state and faults, one labelled line each. Pure formatting (testable, and
// the same strings a screenshot shows).
#pragma once

#include <string>
#include <vector>

#include "live/live_feed.hpp"

namespace emask::host::view {

struct ReadoutLine {
    std::string label;
    std::string value;
    bool warn = false;  // shown highlighted: something was lost or is wrong
};

// "59.9 Hz" (one decimal); a non-finite or negative rate "-".
std::string format_rate(double hz);
// "p50 1.23  p99 2.50  max 3.10 ms (n 1234)"; no samples "no samples yet".
std::string format_latency(const live::LatencySummary& latency);

// The lines, in order: source, device (state, or "replay" when empty),
// faults ("none" when empty or "none"; warn otherwise), rate, exposure→received,
// exposure→warped, frames, skipped (frame_seq gaps), incomplete,
// device-dropped, undelivered (each warns when non-zero), recording.
std::vector<ReadoutLine> readout_lines(const live::FeedStats& stats);

}  // namespace emask::host::view
