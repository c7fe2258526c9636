// The flags a live tracking session takes, shared by `emask track --live`
// and `emask view --live` so that both pick the appliance, start tracking and
// record exactly alike (docs/host-live.md, docs/host-cli.md).
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "cli/device_options.hpp"
#include "live/live_session.hpp"

namespace emask::host::cli {

// As given on the command line (numbers as text, so that a bad value is
// exit 2 naming the flag).
struct LiveSessionFlags {
    DeviceOptions device;          // --device, --serial, --connect-timeout-ms
    std::string duration_s = "0";  // 0: until Ctrl-C / the window closes / the device stops tracking
    std::string rate_hz = "60";
    std::string exposure_us = "2000";
    std::string seeds;  // --seeds FILE (listed seeds) instead of auto detection
    std::string spot_size_px = "4";
    std::string save_every = "0";
    std::string rt_priority = "0";  // SCHED_FIFO priority of the live thread; 0 = normal
    bool json = false;
};

// Adds the device selection, --duration-s, --rate-hz, --exposure-us,
// --seeds, --spot-size-px, --save-every and --json to `cmd`. `--auto N`,
// `--out`, `--model`, `--map` and `--texture` stay the command's own.
void add_live_session_flags(CLI::App& cmd, LiveSessionFlags& flags);

// Checks the flags and fills LiveOptions (model, map, texture, out given by
// the caller; auto_count 0 = 64 unless --seeds), then resolves the appliance
// into options.device_url. Throws CommandFailure: kExitUsage naming the flag
// (or the seed file's line), kExitDevice when no appliance is found.
live::LiveOptions parse_live_session_flags(const LiveSessionFlags& flags, int auto_count,
                                           const std::string& model, const std::string& texture,
                                           const std::string& map, const std::string& out);

// Prints the session's live-summary.json on stdout (for --json).
void print_live_summary(const std::string& summary_path);

}  // namespace emask::host::cli
