// The per-frame step shared by the live pipeline and the replay: one frame's
// spots → SpotDriver → kernel offsets → Warper::apply → a FeedSnapshot
// published latest-wins (snapshot_buffer.hpp).
//
// Neutral pose of a stream: frames are numbered from the first frame that
// has any spot (frame 0 = that frame; later numbers follow frame_seq, so
// frames lost on the link still count). The neutral frame is the map's
// `neutral_frame` in that numbering (absent: 0), or the first frame after it
// if that one never arrived. At the neutral frame the spots measured there
// (not lost) are the neutral pose, the kernels are resolved
// (warp::resolve_kernels, [layout] included) and the Warper is built: the
// only allocation of the stream. Before it the snapshots carry the unwarped
// head. Spots first seen after the neutral frame drive nothing (no neutral
// position); a map's explicit [[spot]] without a layout still needs its spot
// in the neutral frame to drive.
//
// After the neutral frame, step() allocates nothing (the spot list stays
// within the capacity given at construction; longer frames are cut there
// and counted).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "live/live_feed.hpp"
#include "live/snapshot_buffer.hpp"
#include "model/head_model.hpp"
#include "warp/kernels.hpp"
#include "warp/map_file.hpp"
#include "warp/spot_driver.hpp"
#include "warp/tracks.hpp"
#include "warp/warper.hpp"

namespace emask::host::live {

struct WarpFrame {
    std::uint32_t frame_seq = 0;
    std::int64_t mid_exposure_us = 0;  // device clock (replay: frame time)
    int camera_width_px = 0;
    int camera_height_px = 0;
    // Frames since the previous step (>= 1; a gap counts for the lost-spot
    // decay and ramp). The first step ignores it.
    int frames_elapsed = 1;
    std::span<const render::TrackSample> spots;  // what drives the warp
    // What the viewer shows; empty: made from `spots` (state 0/1/2, no flags).
    std::span<const SpotView> views;
    const FeedStats* stats = nullptr;  // copied into the snapshot when given
};

enum class WarpStepResult : std::uint8_t {
    kBeforeNeutral,  // published the unwarped head (no neutral pose yet)
    kWarped,         // offsets applied
    kFailed,         // resolving the kernels failed at the neutral frame: error()
};

class WarpStage {
public:
    // model: the head (non-empty range, else std::invalid_argument); map as
    // parsed (map_name names it in errors); max_spots: the snapshot's spot
    // capacity. Builds the unwarped mesh once.
    WarpStage(model::HeadModel model, warp::WarpMap map, std::string map_name, std::size_t max_spots = 1024);
    ~WarpStage();
    WarpStage(const WarpStage&) = delete;
    WarpStage& operator=(const WarpStage&) = delete;

    // One frame (on the producer's thread). kFailed stays: later steps only
    // publish the unwarped head; error() names the map and the problem.
    WarpStepResult step(const WarpFrame& frame);

    // Readers (any thread).
    bool latest(FeedSnapshot& out) { return buffer_.latest(out); }
    const cv::Mat& texture() const noexcept { return model_.texture; }
    std::uint64_t version() const { return buffer_.version(); }

    // Producer thread only.
    const model::Mesh& mesh() const noexcept;  // the newest warped (or unwarped) mesh
    bool has_neutral() const noexcept { return warper_ != nullptr; }
    // A frame with spots has been seen: stream frame numbers are defined.
    bool started() const noexcept { return started_; }
    const std::string& error() const noexcept { return error_; }
    const std::vector<warp::Kernel>& kernels() const noexcept { return kernels_; }
    const warp::NeutralPose& neutral() const noexcept { return neutral_; }
    double reference_radius_mm() const noexcept { return r_ref_mm_; }
    const warp::WarpMap& map() const noexcept { return map_; }
    // The neutral frame used, in the stream's numbering (frame 0 = the first
    // frame with spots); nullopt before it.
    std::optional<int> neutral_frame() const noexcept;
    // Stream frame number of the last step (frame_seq − the first one's).
    int last_frame() const noexcept { return last_frame_; }
    // Host CLOCK_MONOTONIC µs when the last step's warp was done (before the
    // snapshot copy).
    std::int64_t last_warped_us() const noexcept { return last_warped_us_; }
    std::uint64_t spots_cut() const noexcept { return spots_cut_; }
    std::size_t spots_max() const noexcept { return spots_max_; }

private:
    bool resolve_neutral(const WarpFrame& frame, int stream_frame);
    void publish(const WarpFrame& frame, std::int64_t warped_us);

    model::HeadModel model_;
    warp::WarpMap map_;
    std::string map_name_;
    std::size_t max_spots_;
    double r_ref_mm_ = 0;
    model::Mesh neutral_mesh_;
    std::vector<warp::Kernel> kernels_;
    warp::NeutralPose neutral_;
    std::unique_ptr<warp::Warper> warper_;
    std::unique_ptr<warp::SpotDriver> driver_;
    std::vector<cv::Vec2f> offsets_mm_;
    SnapshotBuffer buffer_;
    bool failed_ = false;
    std::string error_;
    bool started_ = false;
    std::uint32_t first_seq_ = 0;
    int last_frame_ = 0;
    int neutral_stream_frame_ = -1;
    std::int64_t last_warped_us_ = 0;
    std::uint64_t spots_cut_ = 0;
    std::size_t spots_max_ = 0;
};

// render::TrackState for a device spot state: tracked → tracked, lost →
// lost, reacquired → reacquired, predicted → lost (a prediction is not a
// measurement: the warp's lost-spot policy holds or decays it, and the
// neutral pose never takes it).
render::TrackState track_state_of(std::uint8_t device_state) noexcept;

}  // namespace emask::host::live
