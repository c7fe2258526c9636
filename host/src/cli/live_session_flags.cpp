#include "cli/live_session_flags.hpp"

#include <chrono>
#include <fstream>
#include <iostream>
#include <sstream>

#include "device/discovery.hpp"
#include "io/seed_csv.hpp"

namespace emask::host::cli {

void add_live_session_flags(CLI::App& cmd, LiveSessionFlags& f) {
    add_device_options(cmd, f.device);
    cmd.add_option("--duration-s", f.duration_s,
                   "--live: stop after S seconds (default 0: until Ctrl-C, or the device stops tracking)");
    cmd.add_option("--rate-hz", f.rate_hz, "--live: camera frame rate (default 60)");
    cmd.add_option("--exposure-us", f.exposure_us, "--live: exposure per frame in us (default 2000)");
    cmd.add_option("--seeds", f.seeds, "--live: seed CSV id,x,y (listed seeds) instead of --auto");
    cmd.add_option("--spot-size-px", f.spot_size_px, "--live: expected spot diameter in px (default 4)");
    cmd.add_option("--save-every", f.save_every,
                   "--live: render warped/frame_NNNNN.png every K-th frame (default 0: none)");
    cmd.add_option(
        "--rt-priority", f.rt_priority,
        "--live: run the receive-and-warp thread SCHED_FIFO at priority N (1..99; needs CAP_SYS_NICE "
        "or an rtprio limit; default 0: the normal scheduler)");
    cmd.add_flag("--json", f.json, "--live: print live-summary.json on stdout at the end");
}

live::LiveOptions parse_live_session_flags(const LiveSessionFlags& f, int auto_count,
                                           const std::string& model, const std::string& texture,
                                           const std::string& map, const std::string& out) {
    if (model.empty()) throw CommandFailure(kExitUsage, "--live needs --model DIR (the head model)");
    if (map.empty()) throw CommandFailure(kExitUsage, "--live needs --map FILE (the warp map TOML)");
    if (out.empty()) throw CommandFailure(kExitUsage, "--live needs --out DIR (where the recording goes)");
    if (!f.seeds.empty() && auto_count != 0)
        throw CommandFailure(kExitUsage, "give --auto N or --seeds FILE, not both");
    if (!f.device.device.empty() && !f.device.serial.empty())
        throw CommandFailure(kExitUsage, "give --device or --serial, not both");
    live::LiveOptions lo;
    lo.model_path = model;
    lo.texture_path = texture;
    lo.map_path = map;
    lo.out_dir = out;
    if (f.duration_s != "0") lo.duration_s = parse_positive("--duration-s", f.duration_s, 86'400);
    lo.rate_hz = static_cast<int>(parse_unsigned("--rate-hz", f.rate_hz, 1, 1000));
    lo.exposure_us = static_cast<std::uint32_t>(parse_unsigned("--exposure-us", f.exposure_us, 1, 999'999));
    lo.spot_size_px = parse_positive("--spot-size-px", f.spot_size_px, 64);
    lo.save_every = static_cast<int>(parse_unsigned("--save-every", f.save_every, 0, 1'000'000));
    lo.realtime_priority = static_cast<int>(parse_unsigned("--rt-priority", f.rt_priority, 0, 99));
    if (auto_count < 0 || auto_count > 65535)
        throw CommandFailure(kExitUsage, "--auto N needs 1 <= N <= 65535, got " + std::to_string(auto_count));
    lo.auto_count = auto_count == 0 ? 64 : auto_count;
    if (!f.seeds.empty()) {
        const SeedCsv seeds = read_seed_csv(f.seeds);
        if (!seeds.ok()) throw CommandFailure(kExitUsage, seeds.error);
        for (const tracker::Seed& s : seeds.seeds) lo.seeds.push_back({s.id, s.x_px, s.y_px});
        lo.seed_lines = seeds.lines;
        lo.seeds_name = f.seeds;
    }
    lo.connect_timeout = std::chrono::milliseconds(
        parse_unsigned("--connect-timeout-ms", f.device.connect_timeout_ms, 1, 3'600'000));
    auto url = device::resolve_device({f.device.device, f.device.serial}, device::default_discovery());
    if (!url)
        throw CommandFailure(
            url.status().code() == drivers::StatusCode::kInvalidArgument ? kExitUsage : kExitDevice,
            url.status().message());
    lo.device_url = *url;
    return lo;
}

void print_live_summary(const std::string& summary_path) {
    std::ifstream in(summary_path);
    std::ostringstream text;
    text << in.rdbuf();
    std::cout << text.str();
    if (!text.str().empty() && text.str().back() != '\n') std::cout << "\n";
}

}  // namespace emask::host::cli
