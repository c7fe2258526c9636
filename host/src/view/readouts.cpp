#include "view/readouts.hpp"

#include <cmath>
#include <cstdio>

namespace emask::host::view {

namespace {

std::string ms(double us) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", std::isfinite(us) ? us / 1000.0 : 0.0);
    return buf;
}

ReadoutLine counter(const char* label, std::uint64_t value) {
    return {label, std::to_string(value), value != 0};
}

}  // namespace

std::string format_rate(double hz) {
    if (!std::isfinite(hz) || hz < 0) return "-";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f Hz", hz);
    return buf;
}

std::string format_latency(const live::LatencySummary& latency) {
    if (latency.samples == 0) return "no samples yet";
    return "p50 " + ms(latency.p50_us) + "  p99 " + ms(latency.p99_us) + "  max " + ms(latency.max_us) +
           " ms (n " + std::to_string(latency.samples) + ")";
}

std::vector<ReadoutLine> readout_lines(const live::FeedStats& stats) {
    std::vector<ReadoutLine> lines;
    lines.push_back({"source", stats.source.empty() ? "-" : stats.source, false});
    lines.push_back({"device", stats.device_state.empty() ? "replay" : stats.device_state, false});
    // fault_names() says "none" itself when nothing is latched.
    const bool faulted = !stats.faults.empty() && stats.faults != "none";
    lines.push_back({"faults", faulted ? stats.faults : "none", faulted});
    lines.push_back({"rate", format_rate(stats.frame_rate_hz), false});
    lines.push_back({"exposure->received", format_latency(stats.exposure_to_received), false});
    lines.push_back({"exposure->warped", format_latency(stats.exposure_to_warped), false});
    lines.push_back({"frames", std::to_string(stats.frames), false});
    lines.push_back(counter("skipped (seq gaps)", stats.frames_skipped));
    lines.push_back(counter("incomplete", stats.frames_incomplete));
    lines.push_back(counter("device dropped", stats.device_dropped));
    lines.push_back(counter("undelivered", stats.undelivered));
    lines.push_back({"recording", stats.recording ? "on" : "off", false});
    return lines;
}

}  // namespace emask::host::view
