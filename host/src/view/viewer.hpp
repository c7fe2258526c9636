// The `emask view` window: GLFW + OpenGL 3.3 core + Dear ImGui, showing a
// LiveFeed (the live session or a replay) as it produces: the warped head
// (orbit with the left mouse button, zoom with the wheel), the camera-space
// tracking crosses, the spot states, rate / latency / dropped-frame readouts,
// device state and faults, and a record toggle. After every presented new
// snapshot it reports presented(frame_seq, now) to the feed.
// Headless: with a screenshot path it writes the window (head and ImGui) as
// a PNG after `after_frames` new snapshots were presented, and returns.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "live/live_feed.hpp"

namespace emask::host::view {

struct ViewerOptions {
    int width_px = 1280;
    int height_px = 800;
    std::string title = "emask view";
    std::string screenshot_path;  // "" = interactive, until the window is closed
    int after_frames = 30;        // screenshot after this many presented new snapshots (>= 1)
    // Screenshot mode: give up waiting when no new snapshot came for this long
    // while the feed still runs (a stalled device must not hang a script).
    double stall_timeout_s = 20;
    // Polled once per drawn frame: true closes the window as the user would
    // (Ctrl-C in the terminal). Empty = never.
    std::function<bool()> should_close;
};

struct ViewerResult {
    int exit_code = 0;                   // 0 ok, 1 no display / GL failure / feed error / stall
    std::string message;                 // why, one line, when exit_code != 0 (or a warning when 0)
    std::uint64_t frames_presented = 0;  // new snapshots presented
    std::uint32_t last_frame_seq = 0;    // of the last presented snapshot
    bool screenshot_written = false;
};

// True when an X display is named (DISPLAY). GLFW here is X11-only.
bool display_available() noexcept;

// The window, opened before its feed so that a replay's clock (or a live
// session's tracking) starts only once there is something to show it on.
class Viewer {
public:
    Viewer();
    ~Viewer();
    Viewer(const Viewer&) = delete;
    Viewer& operator=(const Viewer&) = delete;

    // Creates the window, the GL 3.3 core context, ImGui and the head's
    // shader. Errors (one line): no display ("no display: set DISPLAY or run
    // under xvfb-run"), GLFW or the context cannot be created, the shaders
    // fail.
    std::optional<std::string> open(const ViewerOptions& options);

    // Shows `feed` until the window is closed, should_close says so, or
    // (screenshot mode) the PNG is written; then stops the feed. Errors
    // (exit_code 1): not open, the PNG cannot be written, the feed failed
    // (its error()), a screenshot stalled. When the feed ends before
    // after_frames snapshots, the screenshot shows the last one and the
    // message says how many came (exit_code 0).
    ViewerResult run(live::LiveFeed& feed);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// open() then run(); an open() error stops the feed and is exit_code 1.
ViewerResult run_viewer(live::LiveFeed& feed, const ViewerOptions& options);

}  // namespace emask::host::view
