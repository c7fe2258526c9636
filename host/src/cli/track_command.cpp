// `emask track`: run the spot tracker offline over a frame sequence or a
// video and write every spot's position in every frame as CSV; with --live,
// track on the appliance and warp the head as frames arrive
// (cli/live_track_command.cpp, docs/host-live.md).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <string>
#include <system_error>
#include <vector>

#include "cli/commands.hpp"
#include "cli/live_track_command.hpp"
#include "emask/tracker/tracker.hpp"
#include "io/frames.hpp"
#include "io/overlay.hpp"
#include "io/seed_csv.hpp"

namespace emask::host {

namespace {

struct TrackOptions {
    std::string frames;
    std::string init;
    int auto_count = 0;
    int window_px = 0;
    std::string out;
    std::string overlay;
    cli::LiveTrackOptions live;
};

int fail(const std::string& message) {
    std::cerr << "emask track: " << message << "\n";
    return 1;
}

template <typename Pixel>
std::span<const tracker::Spot> track_mat(tracker::Tracker& t, const cv::Mat& m) {
    const tracker::ImageView<Pixel> view(m.ptr<Pixel>(0), m.cols, m.rows,
                                         static_cast<std::ptrdiff_t>(m.step[0]));
    return t.track(view);
}

template <typename Pixel>
std::size_t detect_mat(tracker::Tracker& t, const cv::Mat& m) {
    const tracker::ImageView<Pixel> view(m.ptr<Pixel>(0), m.cols, m.rows,
                                         static_cast<std::ptrdiff_t>(m.step[0]));
    return t.detect_and_seed(view);
}

void write_rows(std::FILE* out, int frame, std::span<const tracker::Spot> spots) {
    for (const tracker::Spot& s : spots)
        std::fprintf(out, "%d,%u,%.4f,%.4f,%s,%.2f\n", frame, static_cast<unsigned>(s.id), s.x_px, s.y_px,
                     tracker::to_string(s.state), s.intensity);
}

int run_track(const TrackOptions& o) {
    // Our errors are one line each; OpenCV's own warnings would add more.
    cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
    if (!o.live.model.empty() || !o.live.map.empty() || !o.live.session.device.device.empty())
        return fail("--model, --map and --device are for --live (the offline mode reads --frames)");
    if (o.frames.empty()) return fail("--frames is required (a quoted glob such as 'dir/*.png', or a video)");
    if (o.out.empty()) return fail("--out is required (the CSV to write)");
    const bool use_init = !o.init.empty();
    const bool use_auto = o.auto_count != 0;
    if (use_init == use_auto) return fail("give exactly one of --init FILE or --auto N");
    if (use_auto && (o.auto_count < 1 || o.auto_count > 65535))
        return fail("--auto N needs 1 <= N <= 65535, got " + std::to_string(o.auto_count));
    if (o.window_px < 0 || o.window_px > 48)
        return fail("--window PX needs 0 <= PX <= 48, got " + std::to_string(o.window_px));

    SeedCsv seeds;
    if (use_init) {
        seeds = read_seed_csv(o.init);
        if (!seeds.ok()) return fail(seeds.error);
    }

    FrameReader reader(o.frames);
    if (!reader.error().empty()) return fail(reader.error());
    cv::Mat frame;
    if (!reader.next(frame))
        return fail(reader.error().empty() ? "no frames in '" + o.frames + "'" : reader.error());

    if (!o.overlay.empty()) {
        std::error_code ec;
        std::filesystem::create_directories(o.overlay, ec);
        if (ec || !std::filesystem::is_directory(o.overlay))
            return fail("cannot create the overlay directory '" + o.overlay + "'");
    }

    tracker::TrackerConfig cfg;
    cfg.window_radius_px = o.window_px;
    cfg.max_spots =
        use_auto ? static_cast<std::size_t>(o.auto_count) : std::max<std::size_t>(seeds.seeds.size(), 1);
    tracker::Tracker tracker(cfg);
    tracker.reserve(frame.cols, frame.rows);
    const bool sixteen = frame.depth() == CV_16U;

    if (use_init) {
        std::size_t bad = 0;
        const tracker::TrackerError e = tracker::check_seeds(seeds.seeds, frame.cols, frame.rows, &bad);
        if (e == tracker::TrackerError::kBadCoordinate) {
            const tracker::Seed& s = seeds.seeds[bad];
            char buf[160];
            std::snprintf(buf, sizeof buf,
                          "seed id %u (%s line %d) at (%.2f, %.2f) is outside the %dx%d frame",
                          static_cast<unsigned>(s.id), o.init.c_str(), seeds.lines[bad], s.x_px, s.y_px,
                          frame.cols, frame.rows);
            return fail(buf);
        }
        if (e != tracker::TrackerError::kNone) return fail(o.init + ": " + tracker::to_string(e));
        const tracker::TrackerError set = tracker.set_seeds(seeds.seeds, &bad);
        if (set != tracker::TrackerError::kNone) return fail(o.init + ": " + tracker::to_string(set));
    } else {
        const std::size_t n =
            sixteen ? detect_mat<std::uint16_t>(tracker, frame) : detect_mat<std::uint8_t>(tracker, frame);
        if (n == 0) return fail("--auto: no spots detected on frame 0 ('" + reader.name() + "')");
    }

    std::FILE* out = std::fopen(o.out.c_str(), "w");
    if (!out) return fail("cannot write '" + o.out + "'");
    std::fprintf(out, "frame,id,x,y,state,intensity\n");
    int status = 0;
    for (;;) {
        const std::span<const tracker::Spot> spots =
            sixteen ? track_mat<std::uint16_t>(tracker, frame) : track_mat<std::uint8_t>(tracker, frame);
        write_rows(out, reader.index(), spots);
        if (!o.overlay.empty()) {
            std::string err;
            const std::string path =
                (std::filesystem::path(o.overlay) / reader.name()).replace_extension(".png").string();
            if (!write_overlay(path, frame, spots, err)) {
                status = fail(err);
                break;
            }
        }
        if (!reader.next(frame)) {
            if (!reader.error().empty()) status = fail(reader.error());
            break;
        }
        if ((frame.depth() == CV_16U) != sixteen) {
            status = fail("frame '" + reader.name() + "' changes the bit depth of the sequence");
            break;
        }
    }
    if (std::fclose(out) != 0 && status == 0) status = fail("cannot finish writing '" + o.out + "'");
    return status;
}

}  // namespace

void add_track_command(CLI::App& app) {
    auto opts = std::make_shared<TrackOptions>();
    auto* cmd = app.add_subcommand("track", "Track retroreflective spots offline over frames or a video");
    cmd->add_option("--frames", opts->frames,
                    "Frames: a quoted glob ('dir/*.png', sorted by name) or a video");
    cmd->add_option("--init", opts->init, "Seed CSV with header id,x,y (operator-given spot positions)");
    cmd->add_option("--auto", opts->auto_count, "Detect up to N spots on frame 0 instead of --init");
    cmd->add_option("--window", opts->window_px, "Centroid window half-size in px (default: adaptive)");
    cmd->add_option("--out", opts->out, "Output CSV: frame,id,x,y,state,intensity");
    cmd->add_option("--overlay", opts->overlay, "Directory for frames with tracking crosses drawn");
    cli::add_live_track_options(*cmd, opts->live);
    cmd->callback([opts] {
        int rc = 1;
        try {
            rc = opts->live.live ? cli::run_live_track(opts->live, opts->auto_count, opts->out, opts->init)
                                 : run_track(*opts);
        } catch (const std::exception& e) {
            rc = fail(e.what());
        }
        if (rc != 0) throw CLI::RuntimeError(rc);
    });
}

}  // namespace emask::host
