#include "live/warp_stage.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "emask/drivers/clock.hpp"
#include "mesh/build.hpp"

namespace emask::host::live {

render::TrackState track_state_of(std::uint8_t device_state) noexcept {
    switch (device_state) {
        case 0: return render::TrackState::kTracked;
        case 2: return render::TrackState::kReacquired;
        default: return render::TrackState::kLost;  // 1 lost, 3 predicted (not measured)
    }
}

namespace {

std::uint8_t view_state_of(render::TrackState s) noexcept {
    switch (s) {
        case render::TrackState::kTracked: return 0;
        case render::TrackState::kLost: return 1;
        case render::TrackState::kReacquired: return 2;
    }
    return 1;
}

}  // namespace

WarpStage::WarpStage(model::HeadModel model, warp::WarpMap map, std::string map_name, std::size_t max_spots)
    : model_(std::move(model)), map_(std::move(map)), map_name_(std::move(map_name)), max_spots_(max_spots) {
    if (model_.range.empty()) throw std::invalid_argument("the head model's range map is empty");
    r_ref_mm_ =
        map_.reference_radius_mm > 0 ? map_.reference_radius_mm : warp::median_radius_mm(model_.range);
    neutral_mesh_ = model::build_mesh(model_, model::MeshOptions{});
    buffer_.reserve_spots(max_spots_);
}

WarpStage::~WarpStage() = default;

const model::Mesh& WarpStage::mesh() const noexcept { return warper_ ? warper_->mesh() : neutral_mesh_; }

std::optional<int> WarpStage::neutral_frame() const noexcept {
    if (neutral_stream_frame_ < 0) return std::nullopt;
    return neutral_stream_frame_;
}

bool WarpStage::resolve_neutral(const WarpFrame& frame, int stream_frame) {
    // Once per stream: the neutral frame as a one-frame tracks table, so the
    // offline resolution (neutral_pose, resolve_kernels) is used unchanged.
    warp::Tracks tracks;
    warp::TrackFrame f;
    f.frame = stream_frame;
    for (const render::TrackSample& s : frame.spots) {
        if (std::find_if(f.spots.begin(), f.spots.end(),
                         [&](const render::TrackSample& t) { return t.id == s.id; }) != f.spots.end())
            continue;  // a duplicate id: the first one counts
        f.spots.push_back(s);
        tracks.ids.push_back(s.id);
    }
    std::sort(tracks.ids.begin(), tracks.ids.end());
    tracks.frames.push_back(std::move(f));
    auto pose = warp::neutral_pose(tracks, std::nullopt, map_name_);
    if (!pose || pose->ids.empty()) return false;  // nothing measured here: try the next frame
    auto kernels = warp::resolve_kernels(map_, *pose, r_ref_mm_, map_name_);
    if (!kernels) {
        failed_ = true;
        error_ = kernels.error().message() + " (at the neutral frame " + std::to_string(stream_frame) +
                 " of the live stream)";
        return false;
    }
    neutral_ = std::move(*pose);
    kernels_ = std::move(*kernels);
    warper_ = std::make_unique<warp::Warper>(model_, kernels_, r_ref_mm_, model::MeshOptions{});
    driver_ = std::make_unique<warp::SpotDriver>(kernels_, neutral_, map_.lost, map_.fps);
    offsets_mm_.assign(kernels_.size(), cv::Vec2f(0, 0));
    neutral_stream_frame_ = stream_frame;
    return true;
}

WarpStepResult WarpStage::step(const WarpFrame& frame) {
    WarpStepResult result = WarpStepResult::kBeforeNeutral;
    if (!started_ && !frame.spots.empty()) {
        started_ = true;
        first_seq_ = frame.frame_seq;
    }
    if (started_) {
        // Unsigned distance: frame_seq wraps.
        const std::uint32_t since = frame.frame_seq - first_seq_;
        last_frame_ = static_cast<int>(std::min<std::uint32_t>(since, 1U << 30));
    }
    spots_max_ = std::max(spots_max_, frame.spots.size());
    if (failed_) {
        result = WarpStepResult::kFailed;
    } else if (started_ && !warper_ && last_frame_ >= map_.neutral_frame.value_or(0)) {
        if (resolve_neutral(frame, last_frame_)) {
            driver_->step(frame.spots, 1, offsets_mm_);
            warper_->apply(offsets_mm_);
            result = WarpStepResult::kWarped;
        } else if (failed_) {
            result = WarpStepResult::kFailed;
        }
    } else if (warper_) {
        driver_->step(frame.spots, std::max(1, frame.frames_elapsed), offsets_mm_);
        warper_->apply(offsets_mm_);
        result = WarpStepResult::kWarped;
    }
    last_warped_us_ = static_cast<std::int64_t>(drivers::monotonic_now_us());
    publish(frame, last_warped_us_);
    return result;
}

void WarpStage::publish(const WarpFrame& frame, std::int64_t warped_us) {
    FeedSnapshot& s = buffer_.back();
    s.frame_seq = frame.frame_seq;
    s.mid_exposure_us = frame.mid_exposure_us;
    s.warped_us = warped_us;
    s.camera_width_px = frame.camera_width_px;
    s.camera_height_px = frame.camera_height_px;
    const std::size_t n = std::min(max_spots_, frame.views.empty() ? frame.spots.size() : frame.views.size());
    if (n < (frame.views.empty() ? frame.spots.size() : frame.views.size())) ++spots_cut_;
    s.spots.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        if (!frame.views.empty()) {
            s.spots[i] = frame.views[i];
        } else {
            const render::TrackSample& t = frame.spots[i];
            s.spots[i] = SpotView{
                t.id, static_cast<float>(t.x_px), static_cast<float>(t.y_px), view_state_of(t.state), false,
                false};
        }
    }
    const model::Mesh& m = mesh();
    s.mesh.layout = m.layout;
    s.mesh.position_mm = m.position_mm;
    s.mesh.normal = m.normal;
    s.mesh.uv = m.uv;
    if (s.mesh.triangles.size() != m.triangles.size()) s.mesh.triangles = m.triangles;
    if (frame.stats) s.stats = *frame.stats;
    buffer_.publish();
}

}  // namespace emask::host::live
