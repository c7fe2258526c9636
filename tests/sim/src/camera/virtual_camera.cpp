// The virtual camera's server thread: one client at a time, a real-time
// frame clock, memfd buffers shared with the client, truth per frame.
#include "emask/sim/virtual_camera.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <optional>
#include <random>
#include <thread>

#include "emask/drivers/sim_socket.hpp"
#include "emask/protocol/sim/camera_wire.hpp"
#include "emask/sim/sim_listener.hpp"
#include "sensor_config.hpp"
#include "truth_writer.hpp"

namespace emask::sim {

namespace ps = emask::protocol::sim;
using camera_internal::FrameFate;
using camera_internal::TruthRecord;
using camera_internal::TruthWriter;
using drivers::Status;
using drivers::StatusCode;
using drivers::UniqueFd;

namespace {

// One shared frame buffer: a memfd the sim maps read-write.
struct SharedBuffer {
    UniqueFd fd;
    std::uint8_t* data = nullptr;
    std::size_t mapped_bytes = 0;
    bool with_client = false;  // between FrameReady and Release

    SharedBuffer() = default;
    SharedBuffer(SharedBuffer&& o) noexcept
        : fd(std::move(o.fd)),
          data(std::exchange(o.data, nullptr)),
          mapped_bytes(std::exchange(o.mapped_bytes, 0)),
          with_client(o.with_client) {}
    SharedBuffer& operator=(SharedBuffer&&) = delete;
    SharedBuffer(const SharedBuffer&) = delete;
    ~SharedBuffer() {
        if (data != nullptr) ::munmap(data, mapped_bytes);
    }
};

// A frame is "late" when the simulator reaches it this long after its ready
// time: it is then skipped (and counted), so a stalled host does not make
// the sensor deliver a burst of stale frames.
drivers::MonotonicUs late_limit_us(std::uint32_t frame_duration_us) {
    return std::max<drivers::MonotonicUs>(2ULL * frame_duration_us, 50'000);
}

std::uint64_t mix64(std::uint64_t x) noexcept {  // splitmix64 finaliser
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
}

}  // namespace

class VirtualCamera::Impl {
public:
    Impl(World& world, VirtualCameraOptions options, SimListener listener, UniqueFd wake,
         std::unique_ptr<TruthWriter> truth)
        : world_(world),
          options_(std::move(options)),
          listener_(std::move(listener)),
          wake_(std::move(wake)),
          truth_(std::move(truth)),
          rng_(world.derive_seed("camera")),
          noise_seed_(world.derive_seed("camera-noise")) {
        frame_truth_.dots.reserve(options_.truth_max_dots);
        thread_ = std::thread([this] { run(); });
    }

    ~Impl() {
        stop_.store(true);
        const std::uint64_t one = 1;
        (void)!::write(wake_.get(), &one, sizeof one);
        thread_.join();
    }

    std::vector<std::pair<std::string, std::string>> endpoints() const {
        std::vector<std::pair<std::string, std::string>> out{{"camera", listener_.path()}};
        if (truth_) out.emplace_back("camera.truth", truth_->path());
        return out;
    }

    VirtualCameraStats stats() const {
        VirtualCameraStats s;
        s.frames_made = frames_made_.load();
        s.frames_sent = frames_sent_.load();
        s.dropped_fault = dropped_fault_.load();
        s.dropped_no_buffer = dropped_no_buffer_.load();
        s.dropped_late = dropped_late_.load();
        s.stalled_frames = stalled_.load();
        s.clients = clients_.load();
        s.protocol_errors = protocol_errors_.load();
        if (truth_) {
            s.truth_lines = truth_->lines_written();
            s.truth_overflows = truth_->overflows();
        }
        return s;
    }

    bool flush_truth(int timeout_ms) const { return !truth_ || truth_->flush(timeout_ms); }

private:
    void run();
    void accept_client();
    void drop_client();
    void handle_record(std::span<const std::uint8_t> rec);
    void handle_configure(const ps::CameraConfigBody& body);
    void handle_start();
    void handle_set_exposure(const ps::CameraSetExposure& m);
    void handle_release(std::uint32_t index);
    void send(std::span<const std::uint8_t> rec);
    void send_error(std::uint8_t request, ps::CameraErrorCode code, const std::string& text);
    Status send_with_fds(std::span<const std::uint8_t> rec);
    Status allocate_buffers();
    void free_buffers();

    // The frame clock.
    drivers::MonotonicUs start_of(std::uint64_t k) const { return t0_us_ + k * config_.frame_duration_us; }
    void apply_pending_exposure(drivers::MonotonicUs start_us);
    drivers::MonotonicUs next_ready_us();
    drivers::MonotonicUs next_render_us();
    void produce_frame(drivers::MonotonicUs now_us);
    void send_held_frame();

    World& world_;
    VirtualCameraOptions options_;
    SimListener listener_;
    UniqueFd wake_;
    std::unique_ptr<TruthWriter> truth_;
    std::atomic<bool> stop_{false};
    std::thread thread_;

    UniqueFd client_;
    bool configured_ = false;
    bool streaming_ = false;
    ps::CameraConfigBody config_{};
    std::uint32_t stride_bytes_ = 0;
    std::uint32_t buffer_bytes_ = 0;
    std::uint32_t readout_us_ = 0;
    std::vector<SharedBuffer> buffers_;
    std::unique_ptr<Renderer> renderer_;

    drivers::MonotonicUs t0_us_ = 0;  // start of the first exposure after Start
    std::uint64_t slot_ = 0;          // next exposure slot k
    std::uint64_t sequence_ = 0;      // next sequence number
    std::uint32_t undelivered_ = 0;   // sequence numbers used since the last FrameReady
    std::uint32_t exposure_us_ = 0;   // in effect now
    std::uint32_t gain_milli_ = 0;
    struct Pending {
        std::uint32_t exposure_us;
        std::uint32_t gain_milli;
        drivers::MonotonicUs from_us;  // applies to exposures starting at or after this
    };
    std::optional<Pending> pending_;

    std::mt19937_64 rng_;
    std::uint64_t noise_seed_;
    FrameTruth frame_truth_;
    TruthRecord record_;
    // A frame rendered during its readout waits here for its ready time, so
    // that FrameReady goes out at the end of readout, as a sensor's would,
    // and not a render time later. At most one: the next exposure ends after
    // this readout (frame duration >= readout + 500 us).
    struct HeldFrame {
        ps::CameraRecord record{};
        std::size_t size = 0;
        drivers::MonotonicUs ready_us = 0;
    };
    std::optional<HeldFrame> held_;

    std::atomic<std::uint64_t> frames_made_{0}, frames_sent_{0}, dropped_fault_{0}, dropped_no_buffer_{0},
        dropped_late_{0}, stalled_{0}, clients_{0}, protocol_errors_{0};
};

void VirtualCamera::Impl::run() {
    // Rendering is the heaviest work in the world. On a loaded machine it
    // must not starve the bus, GPIO and light threads: a real drive keeps
    // its SYNC timing whatever the camera does. So this thread yields to
    // them (nice +10; raising priority would need privileges). A camera
    // that then falls behind drops frames as "late", which the firmware
    // sees as it would on a real, overloaded sensor link.
    (void)::setpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)), 10);
    std::array<std::uint8_t, ps::kCameraMaxRecordBytes> buf{};
    while (!stop_.load()) {
        drivers::MonotonicUs now = drivers::monotonic_now_us();
        int timeout_us = 200'000;
        bool frame_due = false;
        if (streaming_ || held_) {
            // The next thing due: the held frame's ready time, or the end of
            // the next exposure (its pixels can be rendered from then on).
            const drivers::MonotonicUs ready = held_ ? held_->ready_us : next_render_us();
            if (ready <= now) {
                // Due now: still look at the client first (without waiting),
                // so the buffers it released while this thread rendered are
                // free again. A camera running behind must not see every
                // buffer as held just because it never read the releases.
                frame_due = true;
                timeout_us = 0;
            } else {
                timeout_us = static_cast<int>(std::min<drivers::MonotonicUs>(ready - now, 200'000));
            }
        }
        std::array<pollfd, 3> fds{
            {{wake_.get(), POLLIN, 0}, {listener_.fd(), POLLIN, 0}, {client_.get(), POLLIN, 0}}};
        const nfds_t n = client_ ? 3 : 2;
        timespec ts{timeout_us / 1'000'000, static_cast<long>(timeout_us % 1'000'000) * 1000L};
        const int rc = ::ppoll(fds.data(), n, &ts, nullptr);
        if (rc <= 0) {  // nothing from the client: timeout (a frame is due) or EINTR
            if (frame_due && held_) {
                send_held_frame();
            } else if (frame_due && streaming_) {
                produce_frame(drivers::monotonic_now_us());
            }
            continue;
        }
        if (fds[0].revents != 0) continue;  // stop_ is set
        // The client first: a client that just closed must be gone before
        // the next one is accepted, or the newcomer would be refused as busy.
        if (n == 3 && fds[2].revents != 0) {
            // Read every waiting request before going back to the clock.
            for (;;) {
                auto got = drivers::receive_sim_record(client_.get(), buf, 0);
                if (!got) {
                    if (got.status().code() == StatusCode::kTimeout) break;
                    if (got.status().code() == StatusCode::kProtocol) {  // oversized: already consumed
                        ++protocol_errors_;
                        send_error(0, ps::CameraErrorCode::kBadRequest, got.status().message());
                        continue;
                    }
                    drop_client();  // closed or failed: everything it held comes back
                    break;
                }
                handle_record(std::span<const std::uint8_t>(buf.data(), *got));
                if (!client_) break;
            }
        }
        if (fds[1].revents != 0) accept_client();
        if (frame_due && held_) {
            send_held_frame();
        } else if (frame_due && streaming_) {
            produce_frame(drivers::monotonic_now_us());
        }
    }
    drop_client();
}

void VirtualCamera::Impl::accept_client() {
    const bool busy = static_cast<bool>(client_);
    auto peer = listener_.accept(
        [busy](ps::SimRole role, std::string& why) {
            if (role != ps::SimRole::kPeer) {
                why = std::string("simcam takes role peer, not ") + ps::to_string(role);
                return ps::WelcomeStatus::kRefused;
            }
            if (busy) {
                why = "the camera is in use by another client (one streamer at a time, like a V4L2 node)";
                return ps::WelcomeStatus::kRoleTaken;
            }
            return ps::WelcomeStatus::kOk;
        },
        200);
    if (!peer) {
        if (peer.status().code() != StatusCode::kTimeout) ++protocol_errors_;
        return;
    }
    client_ = std::move(peer->fd);
    ++clients_;
}

void VirtualCamera::Impl::drop_client() {
    // A client that vanishes (crash, exit) cannot release its buffers: take
    // them all back, as the kernel does when a V4L2 file is closed.
    client_.reset();
    streaming_ = false;
    configured_ = false;
    if (held_) {  // rendered for a client that is gone: its truth still says what the sensor did
        held_.reset();
        if (truth_) (void)truth_->push(record_, frame_truth_.dots);
    }
    pending_.reset();
    free_buffers();
    renderer_.reset();
}

void VirtualCamera::Impl::send(std::span<const std::uint8_t> rec) {
    if (!client_) return;
    Status s = drivers::send_sim_record(client_.get(), rec, 100);
    if (!s) drop_client();
}

void VirtualCamera::Impl::send_error(std::uint8_t request, ps::CameraErrorCode code,
                                     const std::string& text) {
    ps::CameraRecord out{};
    const std::size_t n = ps::encode_camera_error(ps::CameraError{request, code, text}, out);
    send(std::span<const std::uint8_t>(out.data(), n));
}

Status VirtualCamera::Impl::send_with_fds(std::span<const std::uint8_t> rec) {
    std::vector<int> fds;
    for (const SharedBuffer& b : buffers_) fds.push_back(b.fd.get());
    iovec iov{const_cast<std::uint8_t*>(rec.data()), rec.size()};
    std::vector<char> control(CMSG_SPACE(sizeof(int) * fds.size()), 0);
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control.data();
    msg.msg_controllen = control.size();
    cmsghdr* c = CMSG_FIRSTHDR(&msg);
    c->cmsg_level = SOL_SOCKET;
    c->cmsg_type = SCM_RIGHTS;
    c->cmsg_len = CMSG_LEN(sizeof(int) * fds.size());
    std::memcpy(CMSG_DATA(c), fds.data(), sizeof(int) * fds.size());
    for (;;) {
        if (::sendmsg(client_.get(), &msg, MSG_NOSIGNAL) == static_cast<ssize_t>(rec.size()))
            return Status::ok();
        if (errno == EINTR) continue;
        if (errno == EAGAIN || errno == EWOULDBLOCK) {
            pollfd p{client_.get(), POLLOUT, 0};
            if (::poll(&p, 1, 100) > 0) continue;
        }
        return Status::from_errno(errno, "simcam: sending the buffers");
    }
}

Status VirtualCamera::Impl::allocate_buffers() {
    free_buffers();
    const long page = ::sysconf(_SC_PAGESIZE);
    const std::size_t bytes = (buffer_bytes_ + static_cast<std::size_t>(page) - 1) / page * page;
    for (std::uint32_t i = 0; i < config_.buffer_count; ++i) {
        const std::string name = "emask-simcam-" + std::to_string(i);
        SharedBuffer b;
        b.fd = UniqueFd(::memfd_create(name.c_str(), MFD_CLOEXEC | MFD_ALLOW_SEALING));
        if (!b.fd) return Status::from_errno(errno, "memfd_create " + name);
        if (::ftruncate(b.fd.get(), static_cast<off_t>(bytes)) != 0)
            return Status::from_errno(errno, "ftruncate " + name + " to " + std::to_string(bytes) + " bytes");
        // The client maps these; sealing the size means it can never be
        // handed a buffer that shrinks under its mapping (SIGBUS).
        (void)::fcntl(b.fd.get(), F_ADD_SEALS, F_SEAL_SHRINK | F_SEAL_GROW | F_SEAL_SEAL);
        void* p = ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_SHARED, b.fd.get(), 0);
        if (p == MAP_FAILED) return Status::from_errno(errno, "mmap " + name);
        b.data = static_cast<std::uint8_t*>(p);
        b.mapped_bytes = bytes;
        buffers_.push_back(std::move(b));
    }
    return Status::ok();
}

void VirtualCamera::Impl::free_buffers() { buffers_.clear(); }

void VirtualCamera::Impl::handle_record(std::span<const std::uint8_t> rec) {
    const std::uint8_t type_byte = rec.empty() ? 0 : rec[0];
    auto type = ps::peek_camera_type(rec);
    auto refuse = [&](const protocol::DecodeError& e) {
        ++protocol_errors_;
        send_error(type_byte, ps::CameraErrorCode::kBadRequest, "malformed request: " + e.message());
    };
    if (!type) return refuse(type.error());
    ps::CameraRecord out{};
    switch (*type) {
        case ps::CameraMsg::kGetInfo: {
            if (auto d = ps::decode_camera_simple(rec); !d) return refuse(d.error());
            const std::size_t n = ps::encode_camera_info(camera_internal::sensor_info(options_.sensor), out);
            return send(std::span<const std::uint8_t>(out.data(), n));
        }
        case ps::CameraMsg::kValidate: {
            auto d = ps::decode_camera_config_request(rec);
            if (!d) return refuse(d.error());
            const auto reply = camera_internal::validate_config(options_.sensor, *d);
            const std::size_t n = ps::encode_camera_config_reply(ps::CameraMsg::kValidateReply, reply, out);
            return send(std::span<const std::uint8_t>(out.data(), n));
        }
        case ps::CameraMsg::kConfigure: {
            auto d = ps::decode_camera_config_request(rec);
            if (!d) return refuse(d.error());
            return handle_configure(*d);
        }
        case ps::CameraMsg::kStart: {
            if (auto d = ps::decode_camera_simple(rec); !d) return refuse(d.error());
            return handle_start();
        }
        case ps::CameraMsg::kStop: {
            if (auto d = ps::decode_camera_simple(rec); !d) return refuse(d.error());
            streaming_ = false;  // buffers the client holds stay with it until released
            // A frame in readout goes out before the Ack (no FrameReady
            // follows it); the client hands such queued frames back.
            if (held_) send_held_frame();
            if (!client_) return;
            const std::size_t n = ps::encode_camera_ack({ps::CameraMsg::kStop}, out);
            return send(std::span<const std::uint8_t>(out.data(), n));
        }
        case ps::CameraMsg::kSetExposure: {
            auto d = ps::decode_camera_set_exposure(rec);
            if (!d) return refuse(d.error());
            return handle_set_exposure(*d);
        }
        case ps::CameraMsg::kRelease: {
            auto d = ps::decode_camera_release(rec);
            if (!d) return refuse(d.error());
            return handle_release(*d);
        }
        default:
            ++protocol_errors_;
            return send_error(type_byte, ps::CameraErrorCode::kBadRequest,
                              std::string(ps::to_string(*type)) + " is a reply, not a request");
    }
}

void VirtualCamera::Impl::handle_configure(const ps::CameraConfigBody& body) {
    const auto req = static_cast<std::uint8_t>(ps::CameraMsg::kConfigure);
    if (streaming_)
        return send_error(req, ps::CameraErrorCode::kBadState, "configure while streaming (stop first)");
    for (std::size_t i = 0; i < buffers_.size(); ++i) {
        if (buffers_[i].with_client)
            return send_error(req, ps::CameraErrorCode::kBadState,
                              "configure while buffer " + std::to_string(i) + " is held (release it first)");
    }
    // Like VIDIOC_S_FMT: the adjusted configuration is applied and reported.
    const ps::CameraConfigReply reply = camera_internal::validate_config(options_.sensor, body);
    configured_ = false;
    renderer_.reset();
    config_ = reply.config;
    stride_bytes_ = reply.stride_bytes;
    buffer_bytes_ = reply.buffer_size_bytes;
    readout_us_ = reply.readout_us;

    const SimSensorModel& s = options_.sensor;
    CameraModel model;
    model.width_px = config_.width_px;
    model.height_px = config_.height_px;
    model.focal_px = s.focal_px;
    // A centred crop of the sensor: the optical axis stays at the sensor's centre.
    model.cx_px = (s.max_width_px - 1) / 2.0 - (s.max_width_px - config_.width_px) / 2.0;
    model.cy_px = (s.max_height_px - 1) / 2.0 - (s.max_height_px - config_.height_px) / 2.0;
    model.distance_mm = s.distance_mm;
    auto renderer = options_.make_renderer(model);
    if (!renderer) {
        free_buffers();
        return send_error(req, ps::CameraErrorCode::kInternal, "renderer: " + renderer.status().message());
    }
    renderer_ = std::move(*renderer);
    if (Status a = allocate_buffers(); !a) {
        free_buffers();
        return send_error(req, ps::CameraErrorCode::kInternal, a.message());
    }
    exposure_us_ = config_.has_exposure ? config_.exposure_us
                                        : camera_internal::default_exposure_us(s, config_.frame_duration_us);
    gain_milli_ = config_.has_gain ? config_.gain_milli : s.min_gain_milli;
    pending_.reset();
    configured_ = true;

    ps::CameraRecord out{};
    const std::size_t n = ps::encode_camera_config_reply(ps::CameraMsg::kConfigureReply, reply, out);
    if (Status sent = send_with_fds(std::span<const std::uint8_t>(out.data(), n)); !sent) drop_client();
}

void VirtualCamera::Impl::handle_start() {
    const auto req = static_cast<std::uint8_t>(ps::CameraMsg::kStart);
    if (!configured_) return send_error(req, ps::CameraErrorCode::kBadState, "start before configure");
    if (streaming_) return send_error(req, ps::CameraErrorCode::kBadState, "start while streaming");
    // The sensor needs one frame period to start; the first exposure begins then.
    t0_us_ = drivers::monotonic_now_us() + config_.frame_duration_us;
    slot_ = 0;
    sequence_ = 0;
    undelivered_ = 0;
    streaming_ = true;
    ps::CameraRecord out{};
    const std::size_t n = ps::encode_camera_ack({ps::CameraMsg::kStart}, out);
    send(std::span<const std::uint8_t>(out.data(), n));
}

void VirtualCamera::Impl::handle_set_exposure(const ps::CameraSetExposure& m) {
    if (!configured_)
        return send_error(static_cast<std::uint8_t>(ps::CameraMsg::kSetExposure),
                          ps::CameraErrorCode::kBadState, "set-exposure before configure");
    const std::uint32_t gain = m.has_gain ? m.gain_milli : (pending_ ? pending_->gain_milli : gain_milli_);
    const ps::CameraExposureReply applied =
        camera_internal::clamp_exposure(options_.sensor, config_.frame_duration_us, m.exposure_us, gain);
    // Exposures already running keep their settings; the next one to start uses the new ones.
    pending_ = Pending{applied.exposure_us, applied.gain_milli, drivers::monotonic_now_us()};
    if (!streaming_) apply_pending_exposure(pending_->from_us);
    ps::CameraRecord out{};
    const std::size_t n = ps::encode_camera_exposure_reply(applied, out);
    send(std::span<const std::uint8_t>(out.data(), n));
}

void VirtualCamera::Impl::handle_release(std::uint32_t index) {
    if (index >= buffers_.size() || !buffers_[index].with_client) {
        ++protocol_errors_;
        return send_error(static_cast<std::uint8_t>(ps::CameraMsg::kRelease), ps::CameraErrorCode::kInvalid,
                          "release of buffer " + std::to_string(index) +
                              ", which the client does not hold (" + std::to_string(buffers_.size()) +
                              " buffers)");
    }
    buffers_[index].with_client = false;
}

void VirtualCamera::Impl::apply_pending_exposure(drivers::MonotonicUs start_us) {
    if (pending_ && start_us >= pending_->from_us) {
        exposure_us_ = pending_->exposure_us;
        gain_milli_ = pending_->gain_milli;
        pending_.reset();
    }
}

drivers::MonotonicUs VirtualCamera::Impl::next_ready_us() {
    const drivers::MonotonicUs start = start_of(slot_);
    const std::uint32_t exposure =
        pending_ && start >= pending_->from_us ? pending_->exposure_us : exposure_us_;
    return start + exposure + readout_us_;
}

drivers::MonotonicUs VirtualCamera::Impl::next_render_us() { return next_ready_us() - readout_us_; }

void VirtualCamera::Impl::send_held_frame() {
    const HeldFrame held = *held_;
    held_.reset();
    record_.sent_us = drivers::monotonic_now_us();
    send(std::span<const std::uint8_t>(held.record.data(), held.size));
    ++frames_sent_;
    if (truth_) (void)truth_->push(record_, frame_truth_.dots);
}

void VirtualCamera::Impl::produce_frame(drivers::MonotonicUs now_us) {
    const std::uint64_t k = slot_++;
    const drivers::MonotonicUs start = start_of(k);
    apply_pending_exposure(start);
    const std::uint32_t exposure = exposure_us_;
    const drivers::MonotonicUs ready = start + exposure + readout_us_;
    Faults& faults = world_.faults;

    if (start < faults.camera_stall_until_us.load()) {  // the sensor makes nothing: no sequence number used
        ++stalled_;
        return;
    }
    record_ = TruthRecord{};
    record_.sequence = sequence_++;
    ++frames_made_;
    record_.start_us = start;
    record_.mid_exposure_us = start + exposure / 2;
    record_.ready_us = ready;
    record_.exposure_us = exposure;
    record_.gain_milli = gain_milli_;
    const MonotonicUs end = start + exposure;
    record_.angle_rad = world_.turntable.angle_at_rad(record_.mid_exposure_us);
    record_.coax_light = world_.light_exposure(LightChannel::kCoax, start, end);
    record_.photo_light = world_.light_exposure(LightChannel::kPhoto, start, end);
    record_.line_light = world_.light_exposure(LightChannel::kLine, start, end);
    switch (options_.scene) {
        case SceneChoice::kScan: record_.scene = SceneKind::kScan; break;
        case SceneChoice::kTracking: record_.scene = SceneKind::kTracking; break;
        case SceneChoice::kAuto:
            record_.scene =
                record_.coax_light > record_.photo_light ? SceneKind::kTracking : SceneKind::kScan;
            break;
    }
    record_.performance_time_s = static_cast<double>(record_.mid_exposure_us - t0_us_) / 1e6;
    const std::uint32_t jitter = faults.camera_timestamp_jitter_us.load();
    std::int64_t offset = 0;
    if (jitter != 0)
        offset =
            std::uniform_int_distribution<std::int64_t>(-static_cast<std::int64_t>(jitter), jitter)(rng_);
    record_.reported_start_us = static_cast<drivers::MonotonicUs>(
        std::max<std::int64_t>(0, static_cast<std::int64_t>(start) + offset));
    record_.reported_mid_exposure_us = record_.reported_start_us + exposure / 2;

    frame_truth_.dots.clear();
    const double drop_pct = faults.camera_drop_pct.load();
    std::size_t free_index = buffers_.size();
    for (std::size_t i = 0; i < buffers_.size(); ++i) {
        if (!buffers_[i].with_client) {
            free_index = i;
            break;
        }
    }
    if (now_us > ready + late_limit_us(config_.frame_duration_us)) {
        record_.fate = FrameFate::kLate;
        ++dropped_late_;
    } else if (drop_pct > 0 && std::uniform_real_distribution<double>(0.0, 100.0)(rng_) < drop_pct) {
        record_.fate = FrameFate::kDropFault;
        ++dropped_fault_;
    } else if (free_index == buffers_.size()) {
        record_.fate = FrameFate::kNoBuffer;  // V4L2 with no queued buffer: the frame is lost
        ++dropped_no_buffer_;
    } else {
        RenderInput in;
        in.scene = record_.scene;
        in.format =
            config_.format == ps::SimPixelFormat::kRgb888 ? RenderFormat::kRgb888 : RenderFormat::kMono8;
        in.mid_exposure_us = record_.mid_exposure_us;
        in.exposure_us = exposure;
        in.analogue_gain = static_cast<float>(gain_milli_) / 1000.0F;
        in.turntable_angle_rad = record_.angle_rad;
        in.photo_light = record_.photo_light;
        in.coax_light = record_.coax_light;
        in.line_light = record_.line_light;
        in.performance_time_s = record_.performance_time_s;
        in.noise_seed = mix64(noise_seed_ ^ record_.sequence);
        renderer_->render(in, buffers_[free_index].data, stride_bytes_, &frame_truth_);

        ps::CameraFrameReady fr;
        fr.buffer_index = static_cast<std::uint32_t>(free_index);
        fr.sequence = record_.sequence;
        fr.start_of_exposure_us = record_.reported_start_us;
        fr.exposure_us = exposure;
        fr.gain_milli = gain_milli_;
        fr.dropped_before = undelivered_;
        fr.bytes_used = buffer_bytes_;
        HeldFrame held;
        held.size = ps::encode_camera_frame_ready(fr, held.record);
        held.ready_us = ready;
        buffers_[free_index].with_client = true;
        record_.fate = FrameFate::kDelivered;
        record_.buffer = static_cast<std::int32_t>(free_index);
        undelivered_ = 0;
        held_ = held;
        // Rendered within the readout: wait for its end. Later (a loaded
        // host): out at once, and sent_us in the truth shows by how much.
        if (drivers::monotonic_now_us() >= ready) send_held_frame();
        return;
    }
    ++undelivered_;
    if (truth_) (void)truth_->push(record_, frame_truth_.dots);
}

VirtualCamera::VirtualCamera(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
VirtualCamera::~VirtualCamera() = default;

drivers::Expected<std::unique_ptr<VirtualCamera>> VirtualCamera::start(World& world,
                                                                       const VirtualCameraOptions& options) {
    const std::string what = "virtual camera " + options.socket_path;
    if (!options.make_renderer)
        return Status(StatusCode::kInvalidArgument, what + ": no renderer factory (options.make_renderer)");
    if (const std::string bad = camera_internal::check_sensor_model(options.sensor); !bad.empty())
        return Status(StatusCode::kInvalidArgument, what + ": bad " + bad);
    std::unique_ptr<TruthWriter> truth;
    if (!options.truth_dir.empty()) {
        std::error_code ec;
        std::filesystem::create_directories(options.truth_dir, ec);
        auto w = TruthWriter::open(options.truth_dir + "/frames.jsonl", options.truth_queue_frames,
                                   options.truth_max_dots);
        if (!w) return w.status();
        truth = std::move(*w);
    }
    auto listener = SimListener::listen(options.socket_path, ps::SimService::kCamera);
    if (!listener) return listener.status();
    UniqueFd wake(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK));
    if (!wake) return Status::from_errno(errno, what + ": eventfd");
    auto impl =
        std::make_unique<Impl>(world, options, std::move(*listener), std::move(wake), std::move(truth));
    return std::unique_ptr<VirtualCamera>(new VirtualCamera(std::move(impl)));
}

std::vector<std::pair<std::string, std::string>> VirtualCamera::endpoints() const {
    return impl_->endpoints();
}
VirtualCameraStats VirtualCamera::stats() const { return impl_->stats(); }
bool VirtualCamera::flush_truth(int timeout_ms) const { return impl_->flush_truth(timeout_ms); }

}  // namespace emask::sim
