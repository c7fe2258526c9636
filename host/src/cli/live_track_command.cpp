#include "cli/live_track_command.hpp"

#include <chrono>
#include <iostream>
#include <thread>

#include "cli/device_interrupt.hpp"
#include "live/live_session.hpp"

namespace emask::host::cli {

void add_live_track_options(CLI::App& track, LiveTrackOptions& o) {
    track.add_flag("--live", o.live,
                   "Track live on the appliance, warp as frames arrive (docs/host-live.md)");
    track.add_option("--model", o.model, "--live: head model directory (or range map file) to warp");
    track.add_option("--map", o.map, "--live: warp map TOML (docs/host-warp.md)");
    track.add_option("--texture", o.texture, "--live: texture PNG (default: the model's)");
    add_live_session_flags(track, o.session);
}

int run_live_track(const LiveTrackOptions& o, int auto_count, const std::string& out,
                   const std::string& init_seeds) {
    return run_device_command("track", [&]() -> int {
        if (!init_seeds.empty())
            throw CommandFailure(kExitUsage,
                                 "--live takes --seeds FILE, not --init (the offline seed option)");
        const live::LiveOptions lo =
            parse_live_session_flags(o.session, auto_count, o.model, o.texture, o.map, out);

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
        if (o.session.json) {
            print_live_summary(outcome.summary_path);
        } else {
            std::cout << "live outputs in " << out << " (" << outcome.end_reason << ")\n";
        }
        if (outcome.exit_code != 0) throw CommandFailure(outcome.exit_code, outcome.message);
        return 0;
    });
}

}  // namespace emask::host::cli
