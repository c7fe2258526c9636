#include "live/live_summary.hpp"

#include <fstream>

#include <nlohmann/json.hpp>

namespace emask::host::live {

namespace {

nlohmann::json latency_json(const LatencySummary& l) {
    return nlohmann::json{
        {"p50_us", l.p50_us}, {"p99_us", l.p99_us}, {"max_us", l.max_us}, {"samples", l.samples}};
}

}  // namespace

std::string format_summary(const LiveSummary& s) {
    nlohmann::json j;
    j["frames"] = s.frames;
    j["frames_recorded"] = s.frames_recorded;
    j["frames_before_spots"] = s.frames_before_spots;
    j["frames_skipped"] = s.frames_skipped;
    j["frame_seq_gaps"] = s.frame_seq_gaps;
    j["frames_incomplete"] = s.frames_incomplete;
    j["device_dropped"] = s.device_dropped;
    j["undelivered"] = s.undelivered;
    j["rate_hz"] = s.rate_hz;
    j["duration_s"] = s.duration_s;
    j["spots_max"] = s.spots_max;
    j["session_id"] = s.session_id;
    j["session_complete"] = s.session_complete;
    j["latency"] = {{"exposure_to_received", latency_json(s.exposure_to_received)},
                    {"exposure_to_warped", latency_json(s.exposure_to_warped)},
                    {"received_to_warped", latency_json(s.received_to_warped)}};
    j["device"] = s.device;
    return j.dump(2) + "\n";
}

drivers::Status write_summary(const std::string& path, const LiveSummary& summary) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (out) out << format_summary(summary);
    out.close();
    if (!out) return drivers::Status(drivers::StatusCode::kIo, "cannot write '" + path + "'");
    return drivers::Status::ok();
}

}  // namespace emask::host::live
