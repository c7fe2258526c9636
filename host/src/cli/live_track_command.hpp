// `emask track --live`: the options it adds to `emask track` and the run
// (cli/live_track_command.cpp; the offline mode stays in track_command.cpp).
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "cli/live_session_flags.hpp"

namespace emask::host::cli {

struct LiveTrackOptions {
    bool live = false;
    std::string model;
    std::string map;
    std::string texture;
    LiveSessionFlags session;  // device selection and tracking settings, as `emask view --live`
};

// Adds --live and its options to the `track` subcommand. `--auto N` and
// `--out` are track's own (shared with the offline mode): pass them in.
void add_live_track_options(CLI::App& track, LiveTrackOptions& options);

// Runs the live session; returns the exit code (0 ok, 1 device/link/I-O,
// 2 bad arguments or input files, 3 refused, 4 session incomplete) after
// printing one line "emask track: ..." on failure. auto_count 0 = the
// default 64 (unless --seeds).
int run_live_track(const LiveTrackOptions& options, int auto_count, const std::string& out,
                   const std::string& init_seeds);

}  // namespace emask::host::cli
