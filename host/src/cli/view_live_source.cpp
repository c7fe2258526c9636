#include "cli/view_live_source.hpp"

#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>

#include "device/discovery.hpp"
#include "io/seed_csv.hpp"
#include "live/live_session.hpp"

namespace emask::host {

namespace {

// The options as LiveOptions; throws cli::CommandFailure(kExitUsage) naming
// the flag.
live::LiveOptions live_options(const std::string& model, const std::string& texture, const std::string& map,
                               const ViewLiveOptions& o) {
    using cli::CommandFailure;
    using cli::kExitUsage;
    if (o.out.empty()) throw CommandFailure(kExitUsage, "--live needs --out DIR (where the recording goes)");
    if (!o.seeds.empty() && !o.auto_count.empty())
        throw CommandFailure(kExitUsage, "give --auto N or --seeds FILE, not both");
    live::LiveOptions l;
    l.model_path = model;
    l.texture_path = texture;
    l.map_path = map;
    l.out_dir = o.out;
    l.connect_timeout = std::chrono::milliseconds(
        cli::parse_unsigned("--connect-timeout-ms", o.device.connect_timeout_ms, 1, 3'600'000));
    if (o.duration_s != "0") l.duration_s = cli::parse_positive("--duration-s", o.duration_s, 86'400);
    l.rate_hz = static_cast<int>(cli::parse_unsigned("--rate-hz", o.rate_hz, 1, 1000));
    l.exposure_us =
        static_cast<std::uint32_t>(cli::parse_unsigned("--exposure-us", o.exposure_us, 1, 1'000'000));
    if (!o.auto_count.empty())
        l.auto_count = static_cast<int>(cli::parse_unsigned("--auto", o.auto_count, 1, 65'535));
    if (!o.seeds.empty()) {
        const SeedCsv seeds = read_seed_csv(o.seeds);
        if (!seeds.ok()) throw CommandFailure(kExitUsage, seeds.error);
        for (const tracker::Seed& s : seeds.seeds) l.seeds.push_back({s.id, s.x_px, s.y_px});
        l.seed_lines = seeds.lines;
        l.seeds_name = o.seeds;
    }
    l.spot_size_px = cli::parse_positive("--spot-size-px", o.spot_size_px, 64);
    l.save_every = static_cast<int>(cli::parse_unsigned("--save-every", o.save_every, 0, 1'000'000));
    if (!o.device.device.empty() && !o.device.serial.empty())
        throw CommandFailure(kExitUsage, "give --device or --serial, not both");
    return l;
}

}  // namespace

void add_live_source_options(CLI::App& cmd, ViewLiveOptions& o) {
    cli::add_device_options(cmd, o.device);
    cmd.add_option("--out", o.out, "--live: the recording directory (as emask track --live)");
    cmd.add_option("--duration-s", o.duration_s,
                   "--live: end after this many seconds (default: when closed)");
    cmd.add_option("--rate-hz", o.rate_hz, "--live: frame rate (default 60)");
    cmd.add_option("--exposure-us", o.exposure_us, "--live: exposure in µs (default 2000)");
    cmd.add_option("--auto", o.auto_count, "--live: detect up to N spots (default 64)");
    cmd.add_option("--seeds", o.seeds, "--live: seed CSV id,x,y instead of --auto");
    cmd.add_option("--spot-size-px", o.spot_size_px, "--live: spot size in px (default 4)");
    cmd.add_option("--save-every", o.save_every, "--live: write every K-th warped frame as PNG (0: none)");
    cmd.add_flag("--json", o.json, "--live: print live-summary.json on stdout at the end");
}

ViewLiveSource open_live_source(const std::string& model, const std::string& texture, const std::string& map,
                                const ViewLiveOptions& o) {
    ViewLiveSource source;
    live::LiveOptions options;
    try {
        options = live_options(model, texture, map, o);
    } catch (const cli::CommandFailure& e) {
        source.error = e.what();
        source.exit_code = e.code();
        return source;
    }
    auto url = device::resolve_device({o.device.device, o.device.serial}, device::default_discovery());
    if (!url) {
        source.error = url.status().message();
        source.exit_code =
            url.status().code() == drivers::StatusCode::kInvalidArgument ? cli::kExitUsage : cli::kExitDevice;
        return source;
    }
    options.device_url = *url;
    auto session = live::LiveSession::start(options);
    if (!session) {
        source.error = session.status().message();
        source.exit_code = live::exit_code_of(session.status());
        return source;
    }
    source.feed = std::move(*session);
    return source;
}

int finish_live_source(live::LiveFeed& feed, const ViewLiveOptions& o) {
    auto* session = dynamic_cast<live::LiveSession*>(&feed);
    if (session == nullptr) return 0;
    session->stop();
    const live::LiveOutcome outcome = session->wait();
    if (outcome.exit_code != 0 && !outcome.message.empty())
        std::cerr << "emask view: " << outcome.message << "\n";
    if (o.json && !outcome.summary_path.empty()) {
        std::ifstream in(outcome.summary_path);
        std::ostringstream text;
        text << in.rdbuf();
        std::cout << text.str();
        if (!text.str().empty() && text.str().back() != '\n') std::cout << "\n";
    } else if (!outcome.summary_path.empty()) {
        std::cerr << "emask view: the recording is in " << o.out << " (" << outcome.end_reason << ")\n";
    }
    return outcome.exit_code;
}

}  // namespace emask::host
