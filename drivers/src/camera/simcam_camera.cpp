#include "camera/simcam_camera.hpp"

#include <poll.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <sys/stat.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <string>
#include <utility>

#include "camera/config_diff.hpp"
#include "camera/frame_timing.hpp"
#include "camera/mapped_region.hpp"
#include "camera/plane_layout.hpp"
#include "emask/drivers/sim_socket.hpp"
#include "emask/protocol/sim/camera_wire.hpp"

namespace emask::drivers::camera_internal {
namespace {

namespace ps = emask::protocol::sim;

constexpr int kReplyTimeoutMs = 2000;
constexpr int kReleaseTimeoutMs = 100;

using Record = ps::CameraRecord;
std::span<const std::uint8_t> head(const Record& r, std::size_t n) { return {r.data(), n}; }

// Up to kCameraMaxBuffers descriptors arrive with the Configure reply.
struct ReceivedFds {
    std::array<UniqueFd, ps::kCameraMaxBuffers> fds;
    std::size_t count = 0;
};

std::uint32_t gain_to_milli(float gain) {
    if (!(gain > 0.0F)) return 0;
    return static_cast<std::uint32_t>(std::llround(std::min(gain, 1.0e6F) * 1000.0F));
}
float milli_to_gain(std::uint32_t milli) { return static_cast<float>(milli) / 1000.0F; }

PixelFormat from_wire(ps::SimPixelFormat f) {
    return f == ps::SimPixelFormat::kRgb888 ? PixelFormat::kRgb888 : PixelFormat::kMono8;
}

class SimcamCamera final : public Camera {
public:
    SimcamCamera(std::string url, std::string key, std::string path, UniqueFd fd, ps::CameraInfo info)
        : Camera(std::move(url), std::move(key)),
          path_(std::move(path)),
          fd_(std::move(fd)),
          info_(std::move(info)) {}
    // Closing the socket is the whole tear-down: the simulator takes back
    // every buffer of a client that goes away.
    ~SimcamCamera() override = default;

    const ps::CameraInfo& info() const { return info_; }
    // The sensor window of a width x height image: the sim's crops are
    // centred (docs/sim/camera.md), and its steps keep the offsets whole.
    RectPx centred_crop(std::uint32_t width_px, std::uint32_t height_px) const {
        return RectPx{
            static_cast<std::int32_t>((info_.max_width_px - std::min(width_px, info_.max_width_px)) / 2),
            static_cast<std::int32_t>((info_.max_height_px - std::min(height_px, info_.max_height_px)) / 2),
            width_px, height_px};
    }

protected:
    Status do_validate(CameraConfig& config, std::vector<std::string>& notes) override;
    Status do_configure(const CameraConfig& config, CameraConfig& applied, StreamFormat& format) override;
    Status do_start() override;
    Expected<Frame> do_next_frame(std::chrono::milliseconds timeout) override;
    Status do_set_exposure(std::uint32_t exposure_us, std::optional<float> analogue_gain,
                           CameraConfig& active) override;
    Status do_stop() override;
    int do_wait_fd() const noexcept override { return fd_.get(); }
    void do_release(std::uint32_t slot) noexcept override;

private:
    enum class BufferState : std::uint8_t {
        kSim,
        kQueued,
        kHeld
    };  // kQueued: FrameReady read, not yet returned
    struct Buffer {
        MappedRegion region;
        MappedPlanes mapped;
        BufferState state = BufferState::kSim;
    };

    Status fail(StatusCode code, const std::string& what) const {
        return Status(code, context() + ": " + what);
    }
    Status wrap(const Status& s, const std::string& doing) const {
        if (s.code() == StatusCode::kDisconnected)
            return fail(StatusCode::kDisconnected,
                        doing + ": the simulator closed the connection (emask-sim exited?)");
        return fail(s.code(), doing + ": " + s.message());
    }
    // Receives one record (and any descriptors), waiting at most timeout_ms.
    Expected<std::size_t> receive(Record& buf, int timeout_ms, ReceivedFds* fds);
    // Sends a request and waits for its reply of type `reply`; FrameReady
    // records that arrive first are queued for next_frame().
    Expected<std::size_t> request(std::span<const std::uint8_t> rec, ps::CameraMsg reply, Record& buf,
                                  ReceivedFds* fds = nullptr);
    Status error_status(std::span<const std::uint8_t> rec, const char* doing) const;
    Status queue_frame_ready(std::span<const std::uint8_t> rec);
    Frame deliver(const ps::CameraFrameReady& fr);
    Status send_release(std::uint32_t index);
    Status fill_request(const CameraConfig& config, ps::CameraConfigBody& body,
                        std::vector<std::string>* notes) const;

    std::string path_;
    UniqueFd fd_;
    ps::CameraInfo info_;
    std::vector<Buffer> buffers_;
    StreamFormat format_{};
    std::uint32_t held_ = 0;
    // FrameReady records read while waiting for a reply, oldest first.
    std::array<ps::CameraFrameReady, ps::kCameraMaxBuffers> ready_{};
    std::size_t ready_head_ = 0;
    std::size_t ready_count_ = 0;
    bool have_sequence_ = false;
    std::uint64_t last_sequence_ = 0;
};

Expected<std::size_t> SimcamCamera::receive(Record& buf, int timeout_ms, ReceivedFds* fds) {
    alignas(cmsghdr) std::array<char, CMSG_SPACE(sizeof(int) * ps::kCameraMaxBuffers)> control{};
    for (;;) {
        iovec iov{buf.data(), buf.size()};
        msghdr msg{};
        msg.msg_iov = &iov;
        msg.msg_iovlen = 1;
        msg.msg_control = control.data();
        msg.msg_controllen = control.size();
        const ssize_t rc = ::recvmsg(fd_.get(), &msg, MSG_DONTWAIT | MSG_CMSG_CLOEXEC);
        if (rc >= 0) {
            // Take ownership of every descriptor first, so none can leak.
            ReceivedFds local;
            ReceivedFds& into = fds != nullptr ? *fds : local;
            for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
                if (c->cmsg_level != SOL_SOCKET || c->cmsg_type != SCM_RIGHTS) continue;
                const std::size_t n = (c->cmsg_len - CMSG_LEN(0)) / sizeof(int);
                for (std::size_t i = 0; i < n; ++i) {
                    int fd = -1;
                    std::memcpy(&fd, CMSG_DATA(c) + i * sizeof(int), sizeof fd);
                    if (into.count < into.fds.size()) {
                        into.fds[into.count++] = UniqueFd(fd);
                    } else {
                        ::close(fd);
                    }
                }
            }
            if (rc == 0) return Status(StatusCode::kDisconnected, "end of file");
            if ((msg.msg_flags & MSG_TRUNC) != 0)
                return fail(StatusCode::kProtocol,
                            "a simcam record longer than " + std::to_string(buf.size()) + " bytes (dropped)");
            if ((msg.msg_flags & MSG_CTRUNC) != 0)
                return fail(StatusCode::kProtocol, "more buffer descriptors than the " +
                                                       std::to_string(ps::kCameraMaxBuffers) +
                                                       " a camera may have");
            return static_cast<std::size_t>(rc);
        }
        const int err = errno;
        if (err == EINTR) continue;
        if (err == ECONNRESET || err == ENOTCONN)
            return Status(StatusCode::kDisconnected, "connection reset");
        if (err != EAGAIN && err != EWOULDBLOCK) return Status::from_errno(err, "recvmsg");
        if (timeout_ms <= 0) return Status(StatusCode::kTimeout, "no record");
        pollfd p{fd_.get(), POLLIN, 0};
        const MonotonicUs before = monotonic_now_us();
        const int n = ::poll(&p, 1, timeout_ms);
        if (n < 0 && errno != EINTR) return Status::from_errno(errno, "poll");
        if (n == 0) return Status(StatusCode::kTimeout, "no record");
        timeout_ms -= static_cast<int>((monotonic_now_us() - before) / 1000U);
        if (timeout_ms < 1) timeout_ms = 1;  // one more look at what poll reported
    }
}

Status SimcamCamera::error_status(std::span<const std::uint8_t> rec, const char* doing) const {
    auto e = ps::decode_camera_error(rec);
    if (!e)
        return fail(StatusCode::kProtocol,
                    std::string(doing) + ": malformed error record (" + e.error().message() + ")");
    StatusCode code = StatusCode::kProtocol;
    switch (e->code) {
        case ps::CameraErrorCode::kBadState: code = StatusCode::kBadState; break;
        case ps::CameraErrorCode::kInvalid: code = StatusCode::kInvalidArgument; break;
        case ps::CameraErrorCode::kInternal: code = StatusCode::kIo; break;
        case ps::CameraErrorCode::kBadRequest: code = StatusCode::kProtocol; break;
    }
    return fail(code, std::string(doing) + ": the simulator refused: " + e->text);
}

Expected<std::size_t> SimcamCamera::request(std::span<const std::uint8_t> rec, ps::CameraMsg reply,
                                            Record& buf, ReceivedFds* fds) {
    const char* doing = ps::to_string(static_cast<ps::CameraMsg>(rec[0]));
    if (Status s = send_sim_record(fd_.get(), rec, kReplyTimeoutMs); !s) return wrap(s, doing);
    const MonotonicUs deadline = monotonic_now_us() + kReplyTimeoutMs * 1000U;
    for (;;) {
        const MonotonicUs now = monotonic_now_us();
        const int left_ms = now >= deadline ? 0 : static_cast<int>((deadline - now) / 1000U);
        auto n = receive(buf, std::max(left_ms, 1), fds);
        if (!n) {
            if (n.status().code() == StatusCode::kTimeout)
                return fail(StatusCode::kTimeout, std::string("no reply to ") + doing + " within " +
                                                      std::to_string(kReplyTimeoutMs) + " ms");
            return wrap(n.status(), doing);
        }
        const auto bytes = head(buf, *n);
        auto type = ps::peek_camera_type(bytes);
        if (!type) return fail(StatusCode::kProtocol, std::string(doing) + ": " + type.error().message());
        if (*type == reply) return *n;
        if (*type == ps::CameraMsg::kError) return error_status(bytes, doing);
        if (*type == ps::CameraMsg::kFrameReady) {
            if (Status s = queue_frame_ready(bytes); !s) return s;
            continue;
        }
        return fail(StatusCode::kProtocol, std::string(doing) + ": expected " + ps::to_string(reply) +
                                               ", got " + ps::to_string(*type));
    }
}

Status SimcamCamera::queue_frame_ready(std::span<const std::uint8_t> rec) {
    auto fr = ps::decode_camera_frame_ready(rec);
    if (!fr) return fail(StatusCode::kProtocol, "frame-ready: " + fr.error().message());
    if (fr->buffer_index >= buffers_.size() || buffers_[fr->buffer_index].state != BufferState::kSim)
        return fail(StatusCode::kProtocol, "frame-ready names buffer " + std::to_string(fr->buffer_index) +
                                               ", which the simulator does not own");
    if (ready_count_ == ready_.size())
        return fail(StatusCode::kProtocol, "more frame-ready records than buffers");
    buffers_[fr->buffer_index].state = BufferState::kQueued;
    ready_[(ready_head_ + ready_count_) % ready_.size()] = *fr;
    ++ready_count_;
    return Status::ok();
}

Status SimcamCamera::send_release(std::uint32_t index) {
    Record out{};
    const std::size_t n = ps::encode_camera_release(index, out);
    return send_sim_record(fd_.get(), head(out, n), kReleaseTimeoutMs);
}

Status SimcamCamera::fill_request(const CameraConfig& config, ps::CameraConfigBody& body,
                                  std::vector<std::string>* notes) const {
    body.width_px = config.width_px;
    body.height_px = config.height_px;
    switch (config.format) {
        case PixelFormat::kMono8: body.format = ps::SimPixelFormat::kMono8; break;
        case PixelFormat::kRgb888: body.format = ps::SimPixelFormat::kRgb888; break;
        case PixelFormat::kBgr888: body.format = ps::SimPixelFormat::kRgb888; break;
        default: body.format = ps::SimPixelFormat::kMono8; break;  // a luma the tracker reads in place
    }
    if (notes != nullptr && from_wire(body.format) != config.format)
        notes->push_back(std::string("format: the simulated sensor has no ") + to_string(config.format) +
                         " (offers mono8, rgb888)");
    body.frame_duration_us = config.frame_duration_us;
    body.has_exposure = config.exposure_us.has_value();
    body.exposure_us = config.exposure_us.value_or(0);
    body.has_gain = config.analogue_gain.has_value();
    body.gain_milli = config.analogue_gain ? gain_to_milli(*config.analogue_gain) : 0U;
    body.buffer_count = config.buffer_count;
    return Status::ok();
}

Status SimcamCamera::do_validate(CameraConfig& config, std::vector<std::string>& notes) {
    if (config.roi && (config.roi->width_px == 0 || config.roi->height_px == 0))
        return fail(StatusCode::kInvalidArgument, "roi has zero area");
    if (config.roi) {
        // The simulated sensor reads a crop out unscaled, so the image is the
        // ROI's size (the real IMX296's crop window does the same).
        const RectPx& roi = *config.roi;
        if ((config.width_px != 0 || config.height_px != 0) &&
            (config.width_px != roi.width_px || config.height_px != roi.height_px))
            notes.push_back("size " + std::to_string(config.width_px) + "x" +
                            std::to_string(config.height_px) + " -> " + std::to_string(roi.width_px) + "x" +
                            std::to_string(roi.height_px) + ": the simulated sensor does not scale a crop");
        config.width_px = roi.width_px;
        config.height_px = roi.height_px;
    }
    ps::CameraConfigBody body;
    (void)fill_request(config, body, &notes);
    Record out{};
    const std::size_t n = ps::encode_camera_config_request(ps::CameraMsg::kValidate, body, out);
    Record in{};
    auto got = request(head(out, n), ps::CameraMsg::kValidateReply, in);
    if (!got) return got.status();
    auto reply = ps::decode_camera_config_reply(head(in, *got));
    if (!reply) return fail(StatusCode::kProtocol, "validate-reply: " + reply.error().message());
    const ps::CameraConfigBody& c = reply->config;
    config.width_px = c.width_px;
    config.height_px = c.height_px;
    config.format = from_wire(c.format);
    config.frame_duration_us = c.frame_duration_us;
    if (c.has_exposure) config.exposure_us = c.exposure_us;
    if (c.has_gain) config.analogue_gain = milli_to_gain(c.gain_milli);
    config.buffer_count = c.buffer_count;
    if (config.roi) {
        // The sim crops about the sensor's centre only (docs/sim/camera.md):
        // a ROI elsewhere moves there, as a driver moves a crop it cannot do.
        const RectPx centred = centred_crop(c.width_px, c.height_px);
        if (centred != *config.roi)
            notes.push_back("roi " + to_string(*config.roi) + " -> " + to_string(centred) +
                            ": the simulated sensor crops about its centre");
        config.roi = centred;
    }
    std::size_t from = 0;
    while (from < reply->notes.size()) {
        const std::size_t nl = std::min(reply->notes.find('\n', from), reply->notes.size());
        if (nl > from) notes.push_back(reply->notes.substr(from, nl - from));
        from = nl + 1;
    }
    return Status::ok();
}

Status SimcamCamera::do_configure(const CameraConfig& config, CameraConfig& applied, StreamFormat& format) {
    buffers_.clear();
    ready_count_ = 0;
    held_ = 0;
    ps::CameraConfigBody body;
    (void)fill_request(config, body, nullptr);
    Record out{};
    const std::size_t n = ps::encode_camera_config_request(ps::CameraMsg::kConfigure, body, out);
    Record in{};
    ReceivedFds fds;
    auto got = request(head(out, n), ps::CameraMsg::kConfigureReply, in, &fds);
    if (!got) return got.status();
    auto reply = ps::decode_camera_config_reply(head(in, *got));
    if (!reply) return fail(StatusCode::kProtocol, "configure-reply: " + reply.error().message());
    const ps::CameraConfigBody& c = reply->config;
    if (fds.count != c.buffer_count || c.buffer_count < 2)
        return fail(StatusCode::kProtocol, "configure-reply announced " + std::to_string(c.buffer_count) +
                                               " buffers but passed " + std::to_string(fds.count) +
                                               " descriptors");
    auto layout = contiguous_layout(from_wire(c.format), c.width_px, c.height_px, reply->stride_bytes,
                                    reply->buffer_size_bytes);
    if (!layout) return fail(StatusCode::kProtocol, "configure-reply: " + layout.status().message());
    std::vector<Buffer> buffers(c.buffer_count);
    for (std::uint32_t i = 0; i < c.buffer_count; ++i) {
        struct stat st {};
        if (::fstat(fds.fds[i].get(), &st) != 0)
            return Status::from_errno(errno, context() + ": fstat buffer " + std::to_string(i));
        if (static_cast<std::uint64_t>(st.st_size) < reply->buffer_size_bytes)
            return fail(StatusCode::kProtocol, "buffer " + std::to_string(i) + " is " +
                                                   std::to_string(st.st_size) + " bytes, " +
                                                   std::to_string(reply->buffer_size_bytes) + " announced");
        const auto length = static_cast<std::size_t>(st.st_size);
        void* addr = ::mmap(nullptr, length, PROT_READ, MAP_SHARED, fds.fds[i].get(), 0);
        if (addr == MAP_FAILED)
            return Status::from_errno(errno, context() + ": mmap buffer " + std::to_string(i));
        buffers[i].region = MappedRegion(addr, length);
        buffers[i].mapped.base[0] = buffers[i].region.data();
        buffers[i].mapped.size_bytes[0] = length;
        buffers[i].mapped.count = 1;
        if (Status fit = check_fits(*layout, buffers[i].mapped); !fit)
            return fail(StatusCode::kProtocol, "buffer " + std::to_string(i) + ": " + fit.message());
    }
    // The descriptors close here; the mappings keep the memory alive.
    buffers_ = std::move(buffers);
    layout->buffer_count = c.buffer_count;
    layout->device_fourcc = static_cast<std::uint32_t>(c.format);
    format_ = *layout;
    format = *layout;
    applied.width_px = c.width_px;
    applied.height_px = c.height_px;
    applied.format = from_wire(c.format);
    applied.frame_duration_us = c.frame_duration_us;
    if (c.has_exposure) applied.exposure_us = c.exposure_us;
    if (c.has_gain) applied.analogue_gain = milli_to_gain(c.gain_milli);
    applied.buffer_count = c.buffer_count;
    if (config.roi) applied.roi = centred_crop(c.width_px, c.height_px);
    return Status::ok();
}

Status SimcamCamera::do_start() {
    Record out{};
    const std::size_t n = ps::encode_camera_simple(ps::CameraMsg::kStart, out);
    Record in{};
    auto got = request(head(out, n), ps::CameraMsg::kAck, in);
    if (!got) return got.status();
    have_sequence_ = false;
    return Status::ok();
}

Frame SimcamCamera::deliver(const ps::CameraFrameReady& fr) {
    FrameMeta meta;
    meta.sequence = fr.sequence;
    // The sensor counts from 0 at each Start (docs/sim/camera.md), so even
    // the first frame's gap is real.
    const std::uint64_t expected = have_sequence_ ? last_sequence_ + 1 : 0;
    meta.dropped_before =
        fr.sequence >= expected
            ? static_cast<std::uint32_t>(std::min<std::uint64_t>(fr.sequence - expected, UINT32_MAX))
            : 0U;
    have_sequence_ = true;
    last_sequence_ = fr.sequence;
    meta.device_time_us = fr.start_of_exposure_us;
    meta.timestamp_source = TimestampSource::kStartOfExposure;
    meta.exposure_us = fr.exposure_us;
    meta.analogue_gain = milli_to_gain(fr.gain_milli);
    meta.mid_exposure_us = mid_exposure_us(
        StampedExposure{fr.start_of_exposure_us, TimestampSource::kStartOfExposure, fr.exposure_us, 0});
    buffers_[fr.buffer_index].state = BufferState::kHeld;
    ++held_;
    return make_frame(fr.buffer_index, make_view(format_, buffers_[fr.buffer_index].mapped), meta);
}

Expected<Frame> SimcamCamera::do_next_frame(std::chrono::milliseconds timeout) {
    const MonotonicUs deadline = monotonic_now_us() + static_cast<MonotonicUs>(timeout.count()) * 1000U;
    Record in{};
    for (;;) {
        if (ready_count_ > 0) {
            const ps::CameraFrameReady fr = ready_[ready_head_];
            ready_head_ = (ready_head_ + 1) % ready_.size();
            --ready_count_;
            if (fr.bytes_used <
                format_.planes[0].size_bytes) {  // short payload: straight back, shows as a gap
                buffers_[fr.buffer_index].state = BufferState::kSim;
                count_error_buffer();
                if (!send_release(fr.buffer_index)) count_requeue_failure();
                continue;
            }
            return deliver(fr);
        }
        if (held_ >= buffers_.size())
            return fail(StatusCode::kBusy,
                        "all " + std::to_string(buffers_.size()) +
                            " buffers are held by the application (release frames sooner)");
        const MonotonicUs now = monotonic_now_us();
        const int left_ms = now >= deadline ? 0 : static_cast<int>((deadline - now + 999U) / 1000U);
        auto n = receive(in, left_ms, nullptr);
        if (!n) {
            if (n.status().code() == StatusCode::kTimeout)
                return fail(StatusCode::kTimeout,
                            "no frame within " + std::to_string(timeout.count()) + " ms");
            return wrap(n.status(), "waiting for a frame");
        }
        const auto bytes = head(in, *n);
        auto type = ps::peek_camera_type(bytes);
        if (!type) return fail(StatusCode::kProtocol, "while streaming: " + type.error().message());
        if (*type == ps::CameraMsg::kError) return error_status(bytes, "while streaming");
        if (*type != ps::CameraMsg::kFrameReady)
            return fail(StatusCode::kProtocol,
                        std::string("unexpected ") + ps::to_string(*type) + " while streaming");
        if (Status s = queue_frame_ready(bytes); !s) return s;
    }
}

Status SimcamCamera::do_set_exposure(std::uint32_t exposure_us, std::optional<float> analogue_gain,
                                     CameraConfig& active) {
    ps::CameraSetExposure m{exposure_us, analogue_gain.has_value(),
                            analogue_gain ? gain_to_milli(*analogue_gain) : 0U};
    Record out{};
    const std::size_t n = ps::encode_camera_set_exposure(m, out);
    Record in{};
    auto got = request(head(out, n), ps::CameraMsg::kExposureReply, in);
    if (!got) return got.status();
    auto reply = ps::decode_camera_exposure_reply(head(in, *got));
    if (!reply) return fail(StatusCode::kProtocol, "exposure-reply: " + reply.error().message());
    active.exposure_us = reply->exposure_us;
    if (analogue_gain) active.analogue_gain = milli_to_gain(reply->gain_milli);
    return Status::ok();
}

Status SimcamCamera::do_stop() {
    Record out{};
    const std::size_t n = ps::encode_camera_simple(ps::CameraMsg::kStop, out);
    Record in{};
    auto got = request(head(out, n), ps::CameraMsg::kAck, in);
    // Like STREAMOFF: frames read but not yet handed out go back at once;
    // frames the application holds stay readable until released.
    Status result = got ? Status::ok() : got.status();
    while (ready_count_ > 0) {
        const std::uint32_t index = ready_[ready_head_].buffer_index;
        ready_head_ = (ready_head_ + 1) % ready_.size();
        --ready_count_;
        buffers_[index].state = BufferState::kSim;
        if (Status s = send_release(index); !s && result) result = wrap(s, "release");
    }
    return result;
}

void SimcamCamera::do_release(std::uint32_t slot) noexcept {
    if (slot >= buffers_.size() || buffers_[slot].state != BufferState::kHeld) return;
    buffers_[slot].state = BufferState::kSim;
    if (held_ > 0) --held_;
    if (Status s = send_release(slot); !s) count_requeue_failure();
}

std::string where(const DeviceUrl& url, std::string_view key) {
    return url.text + (key.empty() ? "" : " (" + std::string(key) + ")");
}

Expected<ps::CameraInfo> read_info(int fd) {
    Record out{};
    const std::size_t n = ps::encode_camera_simple(ps::CameraMsg::kGetInfo, out);
    if (Status s = send_sim_record(fd, head(out, n), kReplyTimeoutMs); !s) return s;
    Record in{};
    auto got = receive_sim_record(fd, in, kReplyTimeoutMs);
    if (!got) return got.status();
    auto info = ps::decode_camera_info(head(in, *got));
    if (!info) return Status(StatusCode::kProtocol, "get-info: " + info.error().message());
    return *info;
}

}  // namespace

Expected<std::unique_ptr<Camera>> open_simcam_camera(const DeviceUrl& url, std::string_view config_key) {
    const std::string what = "camera: cannot open " + where(url, config_key);
    const std::string path = url.field(0);
    if (path.empty() || url.fields.size() > 1)
        return Status(StatusCode::kInvalidArgument, what + ": expected simcam:/path/to/camera.sock");
    auto fd = connect_sim_socket(path, ps::SimService::kCamera, ps::SimRole::kPeer, where(url, config_key));
    if (!fd) {
        // A second streamer is refused like a V4L2 node in use.
        const bool taken = fd.status().message().find("in use") != std::string::npos;
        return Status(taken ? StatusCode::kBusy : fd.status().code(), "camera: " + fd.status().message());
    }
    auto info = read_info(fd->get());
    if (!info) return Status(info.status().code(), what + ": " + info.status().message());
    std::unique_ptr<Camera> cam = std::make_unique<SimcamCamera>(url.text, std::string(config_key), path,
                                                                 std::move(*fd), std::move(*info));
    return cam;
}

Expected<std::vector<CameraInfo>> list_simcam_cameras(std::string_view device) {
    std::vector<CameraInfo> out;
    if (device.empty()) return out;
    auto url = parse_device_url("simcam:" + std::string(device), "camera list");
    if (!url) return url.status();
    const std::string path(device);
    auto fd = connect_sim_socket(path, ps::SimService::kCamera, ps::SimRole::kPeer, url->text);
    if (!fd) return Status(fd.status().code(), "camera: " + fd.status().message());
    auto info = read_info(fd->get());
    if (!info) return Status(info.status().code(), "camera: " + url->text + ": " + info.status().message());
    CameraInfo ci;
    ci.url = url->text;
    ci.description = "emask-sim virtual camera (" + info->name + ")";
    ci.details.push_back("max size: " + std::to_string(info->max_width_px) + "x" +
                         std::to_string(info->max_height_px) + ", steps " +
                         std::to_string(info->width_step_px) + "/" + std::to_string(info->height_step_px));
    ci.details.push_back("formats: mono8, rgb888");
    ci.details.push_back("exposure_us: " + std::to_string(info->min_exposure_us) + ".." +
                         std::to_string(info->max_exposure_us) + "; analogue_gain (x1000): " +
                         std::to_string(info->min_gain_milli) + ".." + std::to_string(info->max_gain_milli));
    ci.details.push_back("frame_duration_us: " + std::to_string(info->min_frame_duration_us) + ".." +
                         std::to_string(info->max_frame_duration_us) + " (full size)");
    out.push_back(std::move(ci));
    return out;
}

}  // namespace emask::drivers::camera_internal
