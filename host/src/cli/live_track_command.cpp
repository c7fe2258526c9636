#include "cli/live_track_command.hpp"

#include <chrono>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include "cli/device_interrupt.hpp"
#include "device/discovery.hpp"
#include "io/seed_csv.hpp"
#include "live/live_session.hpp"

namespace emask::host::cli {

namespace {

double parse_non_negative(const std::string& flag, const std::string& text) {
    if (text == "0") return 0;
    return parse_positive(flag, text, 1e7);
}

}  // namespace

void add_live_track_options(CLI::App& track, LiveTrackOptions& o) {
    track.add_flag("--live", o.live,
                   "Track live on the appliance, warp as frames arrive (docs/host-live.md)");
    add_device_options(track, o.device);
    track.add_option("--model", o.model, "--live: head model directory (or range map file) to warp");
    track.add_option("--map", o.map, "--live: warp map TOML (docs/host-warp.md)");
    track.add_option("--texture", o.texture, "--live: texture PNG (default: the model's)");
    track.add_option("--duration-s", o.duration_s, "--live: stop after S seconds (default: until Ctrl-C)");
    track.add_option("--rate-hz", o.rate_hz, "--live: camera frame rate (default 60)");
    track.add_option("--exposure-us", o.exposure_us, "--live: exposure per frame in us (default 2000)");
    track.add_option("--seeds", o.seeds, "--live: seed CSV id,x,y (listed seeds) instead of --auto");
    track.add_option("--spot-size-px", o.spot_size_px, "--live: expected spot diameter in px (default 4)");
    track.add_option("--save-every", o.save_every, "--live: render warped/frame_NNNNN.png every K-th frame");
    track.add_flag("--json", o.json, "--live: print live-summary.json on stdout at the end");
}

int run_live_track(const LiveTrackOptions& o, int auto_count, const std::string& out,
                   const std::string& init_seeds) {
    return run_device_command("track", [&]() -> int {
        if (o.model.empty()) throw CommandFailure(kExitUsage, "--live needs --model DIR (the head model)");
        if (o.map.empty()) throw CommandFailure(kExitUsage, "--live needs --map FILE (the warp map TOML)");
        if (out.empty()) throw CommandFailure(kExitUsage, "--live needs --out DIR (the output directory)");
        if (!init_seeds.empty())
            throw CommandFailure(kExitUsage,
                                 "--live takes --seeds FILE, not --init (the offline seed option)");
        if (!o.seeds.empty() && auto_count != 0)
            throw CommandFailure(kExitUsage, "give --auto N or --seeds FILE, not both");
        live::LiveOptions lo;
        lo.model_path = o.model;
        lo.map_path = o.map;
        lo.texture_path = o.texture;
        lo.out_dir = out;
        lo.duration_s = parse_non_negative("--duration-s", o.duration_s);
        lo.rate_hz = static_cast<int>(parse_unsigned("--rate-hz", o.rate_hz, 1, 1000));
        lo.exposure_us =
            static_cast<std::uint32_t>(parse_unsigned("--exposure-us", o.exposure_us, 1, 999999));
        lo.spot_size_px = parse_positive("--spot-size-px", o.spot_size_px, 4095);
        lo.save_every = static_cast<int>(parse_unsigned("--save-every", o.save_every, 0, 1000000));
        lo.auto_count = auto_count == 0 ? 64 : auto_count;
        if (lo.auto_count < 1 || lo.auto_count > 65535)
            throw CommandFailure(kExitUsage,
                                 "--auto N needs 1 <= N <= 65535, got " + std::to_string(auto_count));
        if (!o.seeds.empty()) {
            const SeedCsv seeds = read_seed_csv(o.seeds);
            if (!seeds.ok()) throw CommandFailure(kExitUsage, seeds.error);
            for (const tracker::Seed& s : seeds.seeds) lo.seeds.push_back({s.id, s.x_px, s.y_px});
            lo.seed_lines = seeds.lines;
            lo.seeds_name = o.seeds;
        }
        const auto timeout_ms =
            parse_unsigned("--connect-timeout-ms", o.device.connect_timeout_ms, 1, 3'600'000);
        lo.connect_timeout = std::chrono::milliseconds(timeout_ms);
        if (!o.device.device.empty() && !o.device.serial.empty())
            throw CommandFailure(kExitUsage, "give --device or --serial, not both");
        auto url = device::resolve_device({o.device.device, o.device.serial}, device::default_discovery());
        if (!url)
            throw CommandFailure(
                url.status().code() == drivers::StatusCode::kInvalidArgument ? kExitUsage : kExitDevice,
                url.status().message());
        lo.device_url = *url;

        const InterruptGuard guard;
        auto session = live::LiveSession::start(lo);
        if (!session) throw CommandFailure(live::exit_code_of(session.status()), session.status().message());
        bool stopping = false;
        while ((*session)->running()) {
            if (!stopping && InterruptGuard::interrupted()) {
                std::cerr << "emask track: Ctrl-C: stopping and pulling the session\n";
                InterruptGuard::let_next_one_kill();
                (*session)->stop();
                stopping = true;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
        const live::LiveOutcome outcome = (*session)->wait();
        if (o.json) {
            std::ifstream in(outcome.summary_path);
            std::stringstream text;
            text << in.rdbuf();
            std::cout << text.str();
        } else {
            std::cout << "live outputs in " << out << " (" << outcome.end_reason << ")\n";
        }
        if (outcome.exit_code != 0) throw CommandFailure(outcome.exit_code, outcome.message);
        return 0;
    });
}

}  // namespace emask::host::cli
