#include "live/replay_feed.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "emask/drivers/clock.hpp"
#include "modelio/model_io.hpp"

namespace emask::host::live {

ReplayFeed::ReplayFeed(model::HeadModel model, warp::WarpMap map, const std::string& map_name,
                       warp::Tracks tracks, std::string tracks_name, const ReplayOptions& options)
    : stage_(std::move(model), std::move(map), map_name),
      tracks_(std::move(tracks)),
      tracks_name_(std::move(tracks_name)),
      options_(options) {
    if (tracks_.frames.empty()) throw std::invalid_argument(tracks_name_ + ": no frames to replay");
    if (options_.camera_width_px <= 0 || options_.camera_height_px <= 0) {
        double max_x = 0;
        double max_y = 0;
        for (const warp::TrackFrame& f : tracks_.frames)
            for (const render::TrackSample& s : f.spots) {
                max_x = std::max(max_x, s.x_px);
                max_y = std::max(max_y, s.y_px);
            }
        if (options_.camera_width_px <= 0) options_.camera_width_px = static_cast<int>(std::ceil(max_x)) + 1;
        if (options_.camera_height_px <= 0)
            options_.camera_height_px = static_cast<int>(std::ceil(max_y)) + 1;
    }
    thread_ = std::thread([this] { run(); });
}

drivers::Expected<std::unique_ptr<ReplayFeed>> ReplayFeed::open(const std::string& model_path,
                                                                const std::string& texture_path,
                                                                const std::string& map_path,
                                                                const std::string& tracks_path,
                                                                const ReplayOptions& options) {
    using drivers::Status;
    using drivers::StatusCode;
    auto model = model::load_model(model_path, texture_path);
    if (!model) return Status(StatusCode::kInvalidArgument, model.error().message());
    if (model->range.empty())
        return Status(StatusCode::kInvalidArgument, model_path + ": the range map is empty");
    auto map = warp::read_map(map_path);
    if (!map) return Status(StatusCode::kInvalidArgument, map.error().message());
    auto tracks = warp::read_tracks(tracks_path);
    if (!tracks) return Status(StatusCode::kInvalidArgument, tracks.error().message());
    if (tracks->frames.empty()) return Status(StatusCode::kInvalidArgument, tracks_path + ": no frames");
    try {
        return std::make_unique<ReplayFeed>(std::move(*model), std::move(*map), map_path, std::move(*tracks),
                                            tracks_path, options);
    } catch (const std::exception& e) {
        return Status(StatusCode::kInvalidArgument, e.what());
    }
}

ReplayFeed::~ReplayFeed() {
    stop();
    if (thread_.joinable()) thread_.join();
}

void ReplayFeed::presented(std::uint32_t frame_seq, std::int64_t /*presented_us*/) {
    presented_frame_ = frame_seq;
}

std::string ReplayFeed::error() const {
    const std::lock_guard<std::mutex> lock(error_mutex_);
    return error_;
}

void ReplayFeed::stop() { stop_ = true; }

void ReplayFeed::run() {
    const bool paced = options_.fps > 0;
    const double frame_us = paced ? 1e6 / options_.fps : 0;
    FeedStats stats;
    stats.source = tracks_name_;
    do {
        const auto start_us = static_cast<std::int64_t>(drivers::monotonic_now_us());
        int previous = tracks_.frames.front().frame;
        bool first = true;
        for (const warp::TrackFrame& f : tracks_.frames) {
            if (stop_) break;
            const auto due_us = start_us + static_cast<std::int64_t>(
                                               std::llround((f.frame - tracks_.first_frame()) * frame_us));
            if (paced) {
                // Sleep in short slices so that stop() is honoured quickly.
                for (;;) {
                    const auto now = static_cast<std::int64_t>(drivers::monotonic_now_us());
                    if (now >= due_us || stop_) break;
                    std::this_thread::sleep_for(
                        std::chrono::microseconds(std::min<std::int64_t>(due_us - now, 20000)));
                }
                if (stop_) break;
            }
            WarpFrame w;
            w.frame_seq = static_cast<std::uint32_t>(f.frame);
            w.mid_exposure_us = paced ? due_us : static_cast<std::int64_t>(drivers::monotonic_now_us());
            w.camera_width_px = options_.camera_width_px;
            w.camera_height_px = options_.camera_height_px;
            w.frames_elapsed = first ? 1 : std::max(1, f.frame - previous);
            w.spots = f.spots;
            stats.frames = played_ + 1;
            stats.frame_rate_hz = options_.fps;
            stats.recording = recording_;
            w.stats = &stats;
            first = false;
            previous = f.frame;
            const WarpStepResult result = stage_.step(w);
            if (options_.on_step) options_.on_step(w.frame_seq, result);
            if (result == WarpStepResult::kFailed) {
                const std::lock_guard<std::mutex> lock(error_mutex_);
                error_ = stage_.error();
                stop_ = true;
                break;
            }
            ++played_;
        }
    } while (options_.loop && !stop_);
    running_ = false;
}

}  // namespace emask::host::live
