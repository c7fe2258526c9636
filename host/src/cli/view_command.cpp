// `emask view`: the live viewer window (docs/host-view.md). Two sources:
// a replay of a recorded tracks.csv through the warp (live::ReplayFeed), or
// the appliance itself (--live: live::LiveSession, the same options as
// `emask track --live`). --screenshot renders headless (under Xvfb) and
// writes a PNG after N presented frames.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli/commands.hpp"
#include "cli/device_interrupt.hpp"
#include "cli/device_options.hpp"
#include "cli/view_live_source.hpp"
#include "live/replay_feed.hpp"
#include "modelio/model_io.hpp"
#include "view/viewer.hpp"
#include "warp/map_file.hpp"
#include "warp/tracks.hpp"

namespace emask::host {

namespace {

struct ViewOptions {
    bool live = false;
    std::string model;
    std::string texture;
    std::string map;
    std::string tracks;
    std::string fps = "30";
    bool loop = false;
    std::string camera_size;  // replay: the camera frame the crosses are drawn in
    std::string screenshot;
    std::string after_frames;  // "" = not given (30)
    std::string size = "1280x800";
    ViewLiveOptions live_options;
};

int fail(const std::string& message, int code) {
    std::cerr << "emask view: " << message << "\n";
    return code;
}

bool parse_wxh(const std::string& text, int min_w, int min_h, int max, int& w, int& h) {
    char tail = 0;
    return std::sscanf(text.c_str(), "%dx%d%c", &w, &h, &tail) == 2 && w >= min_w && h >= min_h && w <= max &&
           h <= max;
}

// The process's own arguments, from /proc (CLI11 does not keep argv).
std::vector<std::string> own_arguments() {
    std::ifstream in("/proc/self/cmdline", std::ios::binary);
    std::vector<std::string> args;
    std::string arg;
    while (std::getline(in, arg, '\0')) args.push_back(arg);
    return args;
}

bool on_path(const std::string& program) {
    const char* path = std::getenv("PATH");
    if (path == nullptr) return false;
    const std::string dirs = path;
    std::size_t start = 0;
    while (start <= dirs.size()) {
        const std::size_t end = std::min(dirs.find(':', start), dirs.size());
        const std::string candidate = dirs.substr(start, end - start) + "/" + program;
        if (end > start && ::access(candidate.c_str(), X_OK) == 0) return true;
        start = end + 1;
    }
    return false;
}

// A screenshot needs no one to look at it: with no display but xvfb-run
// installed, run this same command again under a private Xvfb whose screen
// holds the window. Returns only if that is not possible (the viewer then
// reports "no display"); EMASK_VIEW_UNDER_XVFB stops a second round.
void reexec_under_xvfb(int width_px, int height_px) {
    if (std::getenv("EMASK_VIEW_UNDER_XVFB") != nullptr || !on_path("xvfb-run")) return;
    std::vector<std::string> self = own_arguments();
    if (self.empty()) return;
    // The real path: /proc/self/exe, read by the xvfb-run script, would be
    // the shell that runs it.
    std::error_code ec;
    const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (ec || exe.empty()) return;
    self[0] = exe.string();
    const std::string screen = "-screen 0 " + std::to_string(std::max(width_px, 1280)) + "x" +
                               std::to_string(std::max(height_px, 800)) + "x24";
    std::vector<std::string> args = {"xvfb-run", "-a", "-s", screen};
    args.insert(args.end(), self.begin(), self.end());
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::setenv("EMASK_VIEW_UNDER_XVFB", "1", 1);
    std::cerr << "emask view: no display; rendering the screenshot under xvfb-run\n";
    std::cerr.flush();
    std::fflush(stdout);
    ::execvp("xvfb-run", argv.data());
    ::unsetenv("EMASK_VIEW_UNDER_XVFB");  // exec failed: fall through to "no display"
}

int run_view(const ViewOptions& o) {
    if (o.model.empty()) return fail("--model is required (the head model directory)", 2);
    if (o.map.empty()) return fail("--map is required (the warp map TOML, docs/host-warp.md)", 2);
    if (o.live && !o.tracks.empty()) return fail("give either --live or --tracks FILE, not both", 2);
    if (!o.live && o.tracks.empty())
        return fail("give --tracks FILE (replay a recorded session) or --live (the appliance)", 2);
    if (!o.after_frames.empty() && o.screenshot.empty())
        return fail("--after-frames needs --screenshot PNG", 2);
    view::ViewerOptions viewer;
    if (!parse_wxh(o.size, 320, 240, 8192, viewer.width_px, viewer.height_px))
        return fail("--size must be WxH with 320x240 <= WxH <= 8192x8192, got '" + o.size + "'", 2);
    viewer.screenshot_path = o.screenshot;
    live::ReplayOptions replay;
    try {
        if (!o.after_frames.empty())
            viewer.after_frames =
                static_cast<int>(cli::parse_unsigned("--after-frames", o.after_frames, 1, 10'000'000));
        replay.fps = cli::parse_positive("--fps", o.fps, 10'000);
    } catch (const cli::CommandFailure& e) {
        return fail(e.what(), e.code());
    }
    replay.loop = o.loop;
    if (!o.camera_size.empty() &&
        !parse_wxh(o.camera_size, 1, 1, 65535, replay.camera_width_px, replay.camera_height_px))
        return fail("--camera-size must be WxH with 1 <= W, H <= 65535, got '" + o.camera_size + "'", 2);

    if (!viewer.screenshot_path.empty() && !view::display_available())
        reexec_under_xvfb(viewer.width_px, viewer.height_px);

    // The files first: a bad one is exit 2 naming it, display or not.
    struct ReplayInput {
        model::HeadModel model;
        warp::WarpMap map;
        warp::Tracks tracks;
    };
    std::optional<ReplayInput> input;
    if (!o.live) {
        auto model = model::load_model(o.model, o.texture);
        if (!model) return fail(model.error().message(), 2);
        if (model->range.empty()) return fail(o.model + ": the range map is empty", 2);
        auto map = warp::read_map(o.map);
        if (!map) return fail(map.error().message(), 2);
        auto tracks = warp::read_tracks(o.tracks);
        if (!tracks) return fail(tracks.error().message(), 2);
        if (tracks->frames.empty()) return fail(o.tracks + ": no frames", 2);
        input = ReplayInput{std::move(*model), std::move(*map), std::move(*tracks)};
    }

    // The window before its feed: a replay's clock starts, and a live
    // session starts tracking, only once the window is there to show it.
    viewer.title = o.live ? "emask view: live" : "emask view: " + o.tracks;
    // Ctrl-C closes the window like its close button: a live session is then
    // stopped and pulled, not killed.
    const cli::InterruptGuard interrupt;
    viewer.should_close = [] { return cli::InterruptGuard::interrupted(); };
    view::Viewer window;
    if (auto e = window.open(viewer)) return fail(*e, 1);

    std::unique_ptr<live::LiveFeed> feed;
    if (o.live) {
        ViewLiveSource source = open_live_source(o.model, o.texture, o.map, o.live_options);
        if (!source.feed) return fail(source.error, source.exit_code);
        feed = std::move(source.feed);
    } else {
        try {
            feed = std::make_unique<live::ReplayFeed>(std::move(input->model), std::move(input->map), o.map,
                                                      std::move(input->tracks), o.tracks, replay);
        } catch (const std::invalid_argument& e) {
            return fail(e.what(), 2);
        }
    }

    const view::ViewerResult r = window.run(*feed);
    if (cli::InterruptGuard::interrupted()) cli::InterruptGuard::let_next_one_kill();
    if (!r.message.empty()) std::cerr << "emask view: " << r.message << "\n";
    if (r.screenshot_written)
        std::cout << "screenshot " << viewer.screenshot_path << " frame_seq " << r.last_frame_seq
                  << " frames " << r.frames_presented << "\n";
    int code = r.exit_code;
    if (o.live) {
        const int live_code = finish_live_source(*feed, o.live_options);
        if (code == 0) code = live_code;
    }
    return code;
}

}  // namespace

void add_view_command(CLI::App& app) {
    auto opts = std::make_shared<ViewOptions>();
    CLI::App* cmd = app.add_subcommand(
        "view", "The live viewer: the warped head, tracking crosses, spot states and latency readouts");
    cmd->add_option("--model", opts->model, "Head model directory (emask model ...)");
    cmd->add_option("--texture", opts->texture, "Texture PNG or session directory (default: the model's)");
    cmd->add_option("--map", opts->map, "Warp map TOML (docs/host-warp.md)");
    cmd->add_option("--tracks", opts->tracks,
                    "Replay this tracks CSV (emask track / track --live writes it)");
    cmd->add_option("--fps", opts->fps, "Replay rate in frames per second (default 30)");
    cmd->add_flag("--loop", opts->loop, "Replay: start again after the last frame");
    cmd->add_option("--camera-size", opts->camera_size,
                    "Replay: the camera frame WxH the crosses are drawn in (default: the tracks' extent)");
    cmd->add_flag("--live", opts->live, "Drive the appliance and show its frames as they arrive");
    cmd->add_option("--screenshot", opts->screenshot, "Headless: write the window as this PNG and exit");
    cmd->add_option("--after-frames", opts->after_frames, "With --screenshot: after N presented frames (30)");
    cmd->add_option("--size", opts->size, "Window size WxH (default 1280x800)");
    add_live_source_options(*cmd, opts->live_options);
    cmd->allow_extras();
    cmd->callback([opts, cmd] {
        int rc = 0;
        try {
            cli::reject_extras(*cmd);
            rc = run_view(*opts);
        } catch (const cli::CommandFailure& e) {
            rc = fail(e.what(), e.code());
        } catch (const std::exception& e) {
            rc = fail(e.what(), 1);
        }
        if (rc != 0) throw CLI::RuntimeError(rc);
    });
}

}  // namespace emask::host
