// `emask view --live`: the appliance as the viewer's feed, through the live
// session `emask track --live` runs (live/live_session.hpp), with the same
// device selection and tracking options (docs/host-view.md).
#pragma once

#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "cli/live_session_flags.hpp"
#include "live/live_feed.hpp"

namespace emask::host {

// As given on the command line (numbers as text, so that a bad value is
// exit 2 naming the flag).
struct ViewLiveOptions {
    std::string out;                // --out DIR: the recording (tracks.csv, latency.csv, session/, ...)
    std::string auto_count;         // --auto N (default 64 when --seeds is not given)
    cli::LiveSessionFlags session;  // device selection and tracking settings, as `emask track --live`
};

struct ViewLiveSource {
    std::unique_ptr<live::LiveFeed> feed;  // null on failure
    std::string error;                     // one line, when feed is null
    int exit_code = 0;                     // 1 device, 2 arguments/files, 3 refused
};

// Adds the device selection and `track --live` options to `cmd`.
void add_live_source_options(CLI::App& cmd, ViewLiveOptions& options);

// Checks the options, resolves the appliance, connects, starts tracking and
// returns the running session. Never throws.
ViewLiveSource open_live_source(const std::string& model, const std::string& texture, const std::string& map,
                                const ViewLiveOptions& options);

// After the window closed (the viewer has called stop()): waits for the
// session's end (stop sent, outputs written, the device's session pulled),
// prints its one-line reason when it failed and, with --json, the summary.
// Returns its exit code (0; 1 link; 4 the session ended incomplete).
int finish_live_source(live::LiveFeed& feed, const ViewLiveOptions& options);

}  // namespace emask::host
