// emask-measure-live: the host end of a measured live run without warping
// (docs/throughput.md). scripts/measure-live uses it when the `emask` it was
// given has no `track --live`: it drives the appliance with the production
// DeviceClient (host/src/device), records every CentroidFrame's receive time
// and writes the same latency.csv and the counters of live-summary.json
// (warped_us stays empty), so the report is the same minus "→ warped".
//
//   emask-measure-live --device URL --out DIR [--duration-s 600] [--rate-hz 120]
//                      [--spots 64] [--exposure-us 2000] [--spot-size-px 4]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "device/device_client.hpp"

namespace {

namespace device = emask::host::device;
namespace ph = emask::protocol::hid;
using emask::drivers::monotonic_now_us;
using emask::drivers::MonotonicUs;

int fail(int code, const std::string& message) {
    std::cerr << "emask-measure-live: " << message << "\n";
    return code;
}

struct Row {
    std::uint32_t frame_seq;
    MonotonicUs mid_exposure_us;
    MonotonicUs received_us;
};

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"Drive a live tracking run and record each frame's receive time"};
    std::string url, out;
    double duration_s = 600;
    unsigned rate_hz = 120, spots = 64, exposure_us = 2000;
    double spot_size_px = 4;
    app.add_option("--device", url, "hidsock:PATH or hidapi:VID:PID")->required();
    app.add_option("--out", out, "Output directory (latency.csv, live-summary.json)")->required();
    app.add_option("--duration-s", duration_s, "Tracking time")->check(CLI::Range(1.0, 1e6));
    app.add_option("--rate-hz", rate_hz, "Frame rate")->check(CLI::Range(1U, 1000U));
    app.add_option("--spots", spots, "Spots to detect (auto seeding)")->check(CLI::Range(1U, 1000U));
    app.add_option("--exposure-us", exposure_us, "Exposure")->check(CLI::Range(1U, 1000000U));
    app.add_option("--spot-size-px", spot_size_px, "Expected spot diameter")->check(CLI::Range(0.1, 255.0));
    CLI11_PARSE(app, argc, argv);

    std::error_code ec;
    std::filesystem::create_directories(out, ec);
    if (ec) return fail(2, out + ": " + ec.message());
    auto client = device::DeviceClient::connect(url, std::chrono::milliseconds(3000));
    if (!client) return fail(1, client.status().message());

    // Reserved up front: the handler runs on the receive path.
    std::vector<Row> rows;
    rows.reserve(static_cast<std::size_t>(duration_s * rate_hz * 1.1) + 1024);
    std::size_t spots_max = 0;
    client->keep_status_history(false);
    client->on_frame([&](const device::FrameView& f) {
        rows.push_back({f.header.frame_seq, f.header.timestamp_us, f.received_us});
        spots_max = std::max(spots_max, f.spots.size());
    });

    ph::StartTracking start;
    start.frame_rate_hz = static_cast<std::uint16_t>(rate_hz);
    start.exposure_us = exposure_us;
    start.spot_size_q4_px = static_cast<std::uint16_t>(spot_size_px * 16.0 + 0.5);
    start.seed_mode = ph::SeedMode::kAuto;
    start.max_spots = static_cast<std::uint16_t>(spots);
    auto started = client->command_ok(start);
    if (!started) return fail(3, "start-tracking: " + started.status().message());
    const MonotonicUs t0 = monotonic_now_us();
    const auto end_us = t0 + static_cast<MonotonicUs>(duration_s * 1e6);
    std::optional<ph::Status> last;
    while (monotonic_now_us() < end_us) {
        client->pump(std::chrono::milliseconds(100));
        last = client->last_status();
        if (last && last->state != ph::DaemonState::kTracking && monotonic_now_us() > t0 + 5'000'000) break;
    }
    auto stopped = client->command_ok(ph::Stop{});
    client->pump(std::chrono::milliseconds(500));
    auto status = client->status();

    std::ofstream csv(out + "/latency.csv");
    csv << "frame_seq,mid_exposure_us,received_us,warped_us\n";
    for (const Row& r : rows) csv << r.frame_seq << ',' << r.mid_exposure_us << ',' << r.received_us << ",\n";
    const device::DeviceClientCounters& c = client->counters();
    nlohmann::json s = {{"frames", c.frames},
                        {"frames_skipped", 0},
                        {"frame_seq_gaps", c.frame_seq_gaps},
                        {"frames_incomplete", c.frames_incomplete},
                        {"rate_hz", rate_hz},
                        {"duration_s", (monotonic_now_us() - t0) / 1e6},
                        {"spots_max", spots_max},
                        {"device", url},
                        {"warped", false}};
    if (status) {
        s["device_dropped"] = status->dropped_frame_count;
        s["undelivered"] = status->undelivered_report_count;
        s["session_id"] = status->session_id;
    }
    std::ofstream(out + "/live-summary.json") << s.dump(1) << "\n";
    if (!csv) return fail(1, out + "/latency.csv: write failed");
    if (!stopped) return fail(1, "stop: " + stopped.status().message());
    std::printf("%zu frames, %llu gaps, %llu incomplete\n", rows.size(),
                static_cast<unsigned long long>(c.frame_seq_gaps),
                static_cast<unsigned long long>(c.frames_incomplete));
    return 0;
}
