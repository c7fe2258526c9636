// The backend-independent half of Camera: the state machine, Frame handles,
// stats, and the wording of adjustments.
#include "emask/drivers/camera.hpp"

#include <string>
#include <utility>

#include "camera/config_diff.hpp"

namespace emask::drivers {

const char* to_string(PixelFormat format) noexcept {
    switch (format) {
        case PixelFormat::kMono8: return "mono8";
        case PixelFormat::kMono16: return "mono16";
        case PixelFormat::kRgb888: return "rgb888";
        case PixelFormat::kBgr888: return "bgr888";
        case PixelFormat::kYuyv: return "yuyv";
        case PixelFormat::kYuv420: return "yuv420";
        case PixelFormat::kNv12: return "nv12";
    }
    return "unknown";
}

std::optional<PixelFormat> pixel_format_from_string(std::string_view name) noexcept {
    for (PixelFormat f :
         {PixelFormat::kMono8, PixelFormat::kMono16, PixelFormat::kRgb888, PixelFormat::kBgr888,
          PixelFormat::kYuyv, PixelFormat::kYuv420, PixelFormat::kNv12}) {
        if (name == to_string(f)) return f;
    }
    return std::nullopt;
}

std::uint32_t plane_count(PixelFormat format) noexcept {
    switch (format) {
        case PixelFormat::kYuv420: return 3;
        case PixelFormat::kNv12: return 2;
        default: return 1;
    }
}

bool has_luma8(PixelFormat format) noexcept {
    switch (format) {
        case PixelFormat::kMono8:
        case PixelFormat::kYuyv:
        case PixelFormat::kYuv420:
        case PixelFormat::kNv12: return true;
        default: return false;
    }
}

const char* to_string(TimestampSource source) noexcept {
    switch (source) {
        case TimestampSource::kStartOfExposure: return "start-of-exposure";
        case TimestampSource::kEndOfFrame: return "end-of-frame";
        case TimestampSource::kReceiveTime: return "receive-time";
    }
    return "unknown";
}

const char* to_string(CameraState state) noexcept {
    switch (state) {
        case CameraState::kOpen: return "open";
        case CameraState::kConfigured: return "configured";
        case CameraState::kStreaming: return "streaming";
    }
    return "unknown";
}

std::optional<LumaView> FrameView::luma8() const noexcept {
    if (!has_luma8(format) || plane_count == 0 || planes[0].data == nullptr) return std::nullopt;
    LumaView luma;
    luma.data = planes[0].data;
    luma.width_px = width_px;
    luma.height_px = height_px;
    luma.stride_bytes = planes[0].stride_bytes;
    luma.step_bytes = format == PixelFormat::kYuyv ? 2U : 1U;
    return luma;
}

Frame::Frame(Frame&& other) noexcept
    : owner_(std::exchange(other.owner_, nullptr)),
      slot_(other.slot_),
      view_(other.view_),
      meta_(other.meta_) {}

Frame& Frame::operator=(Frame&& other) noexcept {
    if (this != &other) {
        release();
        owner_ = std::exchange(other.owner_, nullptr);
        slot_ = other.slot_;
        view_ = other.view_;
        meta_ = other.meta_;
    }
    return *this;
}

void Frame::release() noexcept {
    if (owner_ == nullptr) return;
    FrameReleaser* owner = std::exchange(owner_, nullptr);
    view_ = FrameView{};
    owner->release_frame(slot_);
}

std::string Camera::context() const {
    std::string s = "camera: " + url_;
    if (!config_key_.empty()) s += " (" + config_key_ + ")";
    return s;
}

Status Camera::bad_state(const char* verb, const char* allowed) const {
    return Status(StatusCode::kBadState, context() + ": " + verb + "() in state " + to_string(state_) +
                                             " (allowed in: " + allowed + ")");
}

Expected<ValidateResult> Camera::validate(CameraConfig& config) {
    if (state_ != CameraState::kOpen && state_ != CameraState::kConfigured)
        return bad_state("validate", "open, configured");
    const CameraConfig asked = config;
    ValidateResult result;
    Status s = do_validate(config, result.notes);
    if (!s) return s;
    for (std::string& line : camera_internal::describe_adjustments(asked, config))
        result.notes.push_back(line);
    result.status = config == asked ? ConfigStatus::kValid : ConfigStatus::kAdjusted;
    return result;
}

Status Camera::configure(const CameraConfig& config) {
    if (state_ != CameraState::kOpen && state_ != CameraState::kConfigured)
        return bad_state("configure", "open, configured");
    if (frames_held_ != 0)
        return Status(StatusCode::kBusy, context() + ": configure() while " + std::to_string(frames_held_) +
                                             " frame(s) are still held (release them first)");
    CameraConfig checked = config;
    std::vector<std::string> notes;
    Status s = do_validate(checked, notes);
    if (!s) return s;
    if (!(checked == config)) {
        std::string what;
        for (const std::string& line : camera_internal::describe_adjustments(config, checked))
            what += (what.empty() ? "" : "; ") + line;
        return Status(StatusCode::kInvalidArgument,
                      context() + ": configuration needs adjusting (call validate() first): " + what);
    }
    CameraConfig applied = config;
    StreamFormat format;
    s = do_configure(config, applied, format);
    if (!s) {
        // The backend released what it had; nothing is configured any more.
        state_ = CameraState::kOpen;
        return s;
    }
    active_ = applied;
    format_ = format;
    state_ = CameraState::kConfigured;
    return Status::ok();
}

Status Camera::start() {
    if (state_ != CameraState::kConfigured) return bad_state("start", "configured");
    Status s = do_start();
    if (s) state_ = CameraState::kStreaming;
    return s;
}

Expected<Frame> Camera::next_frame(std::chrono::milliseconds timeout) {
    if (state_ != CameraState::kStreaming) return bad_state("next_frame", "streaming");
    if (timeout.count() < 0) timeout = std::chrono::milliseconds(0);
    return do_next_frame(timeout);
}

Status Camera::set_exposure(std::uint32_t exposure_us, std::optional<float> analogue_gain) {
    if (state_ != CameraState::kConfigured && state_ != CameraState::kStreaming)
        return bad_state("set_exposure", "configured, streaming");
    return do_set_exposure(exposure_us, analogue_gain, active_);
}

Status Camera::stop() {
    if (state_ == CameraState::kConfigured) return Status::ok();
    if (state_ != CameraState::kStreaming) return bad_state("stop", "streaming, configured");
    Status s = do_stop();
    // Even a failed STREAMOFF leaves us unable to stream: report it, but
    // do not pretend to still be running.
    state_ = CameraState::kConfigured;
    return s;
}

int Camera::wait_fd() const noexcept { return state_ == CameraState::kStreaming ? do_wait_fd() : -1; }

Frame Camera::make_frame(std::uint32_t slot, const FrameView& view, const FrameMeta& meta) noexcept {
    ++stats_.frames_delivered;
    stats_.frames_dropped += meta.dropped_before;
    ++frames_held_;
    return Frame(this, slot, view, meta);
}

void Camera::release_frame(std::uint32_t slot) noexcept {
    if (frames_held_ > 0) --frames_held_;
    do_release(slot);
}

}  // namespace emask::drivers
