// A LiveFeed that plays a recorded tracks.csv (`emask track` / `emask track
// --live` write it) through the warp stage on its own thread, at a fixed
// rate: `emask view --tracks`, and the tests' stand-in for the appliance.
//
// Frame k of the file is stepped at start + (frame_k − first_frame) / fps
// (so gaps in the frame numbers keep their time and count for the lost-spot
// policy); frame_seq = the file's frame number, mid_exposure_us = the time
// the frame was due (host CLOCK_MONOTONIC, so exposure_to_warped is the
// replay's own scheduling delay). fps <= 0 plays as fast as it can (tests).
// Ends after the last frame (loop = false) or starts again (loop = true).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "emask/drivers/status.hpp"
#include "live/live_feed.hpp"
#include "live/warp_stage.hpp"
#include "model/head_model.hpp"
#include "warp/map_file.hpp"
#include "warp/tracks.hpp"

namespace emask::host::live {

struct ReplayOptions {
    double fps = 30;          // <= 0: as fast as possible
    bool loop = false;        // start again after the last frame
    int camera_width_px = 0;  // for the crosses; 0: the largest x + 1 in the file
    int camera_height_px = 0;
    // Called on the replay thread after each frame's step (tests, progress).
    std::function<void(std::uint32_t frame_seq, WarpStepResult result)> on_step;
};

class ReplayFeed : public LiveFeed {
public:
    // Starts the thread. Errors are thrown as std::invalid_argument with a
    // message naming what is wrong (an empty model, no frames in tracks).
    ReplayFeed(model::HeadModel model, warp::WarpMap map, const std::string& map_name, warp::Tracks tracks,
               std::string tracks_name, const ReplayOptions& options);
    // Opens the files: model (modelio::load_model, texture_path optional),
    // map and tracks. Errors: the first reader's error, one line naming the
    // file.
    static drivers::Expected<std::unique_ptr<ReplayFeed>> open(const std::string& model_path,
                                                               const std::string& texture_path,
                                                               const std::string& map_path,
                                                               const std::string& tracks_path,
                                                               const ReplayOptions& options);
    ~ReplayFeed() override;

    const cv::Mat& texture() const override { return stage_.texture(); }
    bool latest(FeedSnapshot& out) override { return stage_.latest(out); }
    void set_recording(bool on) override { recording_ = on; }  // nothing to record in a replay
    void presented(std::uint32_t frame_seq, std::int64_t presented_us) override;
    bool running() const override { return running_; }
    std::string error() const override;
    void stop() override;

    // Frames stepped so far (every pass of a loop counts).
    std::uint64_t frames_played() const noexcept { return played_; }
    // The last frame the viewer reported presented (0 before any), and when.
    std::uint32_t last_presented_frame() const noexcept { return presented_frame_; }

private:
    void run();

    WarpStage stage_;
    warp::Tracks tracks_;
    std::string tracks_name_;
    ReplayOptions options_;
    std::atomic<bool> stop_{false};
    std::atomic<bool> running_{true};
    std::atomic<bool> recording_{false};
    std::atomic<std::uint64_t> played_{0};
    std::atomic<std::uint32_t> presented_frame_{0};
    mutable std::mutex error_mutex_;
    std::string error_;
    std::thread thread_;
};

}  // namespace emask::host::live
