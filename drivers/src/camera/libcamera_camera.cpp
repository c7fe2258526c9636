#include "camera/libcamera_camera.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/mman.h>
#include <unistd.h>

#include <libcamera/camera.h>
#include <libcamera/camera_manager.h>
#include <libcamera/control_ids.h>
#include <libcamera/controls.h>
#include <libcamera/formats.h>
#include <libcamera/framebuffer.h>
#include <libcamera/framebuffer_allocator.h>
#include <libcamera/property_ids.h>
#include <libcamera/request.h>
#include <libcamera/stream.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>
#include <map>
#include <mutex>
#include <string>
#include <utility>

#include "camera/bounded_ring.hpp"
#include "camera/config_diff.hpp"
#include "camera/frame_timing.hpp"
#include "camera/mapped_region.hpp"
#include "camera/plane_layout.hpp"
#include "camera/v4l2_formats.hpp"
#include "emask/drivers/unique_fd.hpp"

namespace emask::drivers::camera_internal {
namespace {

namespace lc = libcamera;

constexpr std::uint32_t fourcc(char a, char b, char c, char d) {
    return static_cast<std::uint32_t>(a) | (static_cast<std::uint32_t>(b) << 8) |
           (static_cast<std::uint32_t>(c) << 16) | (static_cast<std::uint32_t>(d) << 24);
}
// libcamera 0.0.3 has no R16 yet (later releases do); asking for it lets
// validate() say so instead of us guessing.
constexpr std::uint32_t kR16 = fourcc('R', '1', '6', ' ');

std::string errno_text(int err) { return std::strerror(err); }

// libcamera allows one CameraManager per process (a second aborts), so all
// cameras and listings share this one; it stops when the last user goes.
Expected<std::shared_ptr<lc::CameraManager>> shared_manager() {
    static std::mutex mutex;
    static std::weak_ptr<lc::CameraManager> weak;
    std::lock_guard lock(mutex);
    if (auto existing = weak.lock()) return existing;
    // Logging is left to the process: libcamera reads LIBCAMERA_LOG_LEVELS
    // when it first logs (logSetLevel("*") does not reach categories that
    // register later, so the environment is the one reliable switch).
    auto manager = std::make_shared<lc::CameraManager>();
    if (const int r = manager->start(); r < 0)
        return Status(StatusCode::kIo, "libcamera: cannot start the camera manager: " + errno_text(-r));
    weak = manager;
    return manager;
}

bool all_digits(const std::string& s) {
    return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// Camera ids may contain ':' (UVC ids do), so the id is every URL field.
std::string camera_name(const DeviceUrl& url) {
    std::string name;
    for (std::size_t i = 0; i < url.fields.size(); ++i) name += (i ? ":" : "") + url.fields[i];
    return name;
}

Expected<std::shared_ptr<lc::Camera>> find_camera(lc::CameraManager& manager, const std::string& name) {
    const std::vector<std::shared_ptr<lc::Camera>> cameras = manager.cameras();
    std::shared_ptr<lc::Camera> found;
    if (all_digits(name)) {
        const unsigned long index = std::stoul(name);
        if (index < cameras.size()) found = cameras[index];
    } else {
        found = manager.get(name);
    }
    if (!found)
        return Status(StatusCode::kNotFound,
                      "libcamera: no camera '" + name + "' (found " + std::to_string(cameras.size()) +
                          " cameras; is the sensor connected and enabled? cam --list)");
    return found;
}

template <typename T>
std::optional<T> value_as(const lc::ControlValue& v) {
    if (v.type() != lc::details::control_type<T>::value || v.isArray()) return std::nullopt;
    return v.get<T>();
}

template <typename T>
const lc::ControlInfo* control_info(const lc::ControlInfoMap& map, const lc::Control<T>& control) {
    const auto it = map.find(&control);
    return it == map.end() ? nullptr : &it->second;
}

template <typename T>
bool clamp_to_info(T& value, const lc::ControlInfo& info) {
    const auto lo = value_as<T>(info.min());
    const auto hi = value_as<T>(info.max());
    if (lo && hi && *lo <= *hi) value = std::clamp(value, *lo, *hi);
    return lo && hi;
}

std::string formats_text(const lc::StreamConfiguration& sc) {
    std::string s;
    for (const lc::PixelFormat& f : sc.formats().pixelformats()) s += (s.empty() ? "" : ", ") + f.toString();
    return s.empty() ? std::string("none") : s;
}

class LibcameraCamera final : public Camera {
public:
    LibcameraCamera(std::string url, std::string key, std::shared_ptr<lc::CameraManager> manager,
                    std::shared_ptr<lc::Camera> camera)
        : Camera(std::move(url), std::move(key)), manager_(std::move(manager)), camera_(std::move(camera)) {}

    ~LibcameraCamera() override {
        if (streaming()) (void)do_stop();
        free_buffers();
        camera_->release();
        camera_.reset();
        manager_.reset();  // last user: the manager stops
    }

protected:
    Status do_validate(CameraConfig& config, std::vector<std::string>& notes) override;
    Status do_configure(const CameraConfig& config, CameraConfig& applied, StreamFormat& format) override;
    Status do_start() override;
    Expected<Frame> do_next_frame(std::chrono::milliseconds timeout) override;
    Status do_set_exposure(std::uint32_t exposure_us, std::optional<float> analogue_gain,
                           CameraConfig& active) override;
    Status do_stop() override;
    int do_wait_fd() const noexcept override { return event_.get(); }
    void do_release(std::uint32_t slot) noexcept override;

private:
    struct Completion {
        std::uint32_t slot = 0;
        bool cancelled = false;
    };
    enum class SlotState : std::uint8_t { kIdle, kQueued, kHeld };
    struct Slot {
        std::unique_ptr<lc::Request> request;
        lc::FrameBuffer* buffer = nullptr;
        MappedPlanes mapped;
        SlotState state = SlotState::kIdle;
    };

    Status fail(StatusCode code, const std::string& what) const {
        return Status(code, context() + ": " + what);
    }
    // The stream configuration for `config`; validate() already run on it.
    Expected<std::unique_ptr<lc::CameraConfiguration>> make_configuration(
        const CameraConfig& config, lc::CameraConfiguration::Status& status);
    void set_request_controls(lc::ControlList& list) const;
    Status queue(std::uint32_t slot);
    void free_buffers() noexcept;
    // Runs on libcamera's thread: records the completion, wakes the loop.
    void on_request_completed(lc::Request* request);

    std::shared_ptr<lc::CameraManager> manager_;
    std::shared_ptr<lc::Camera> camera_;
    std::unique_ptr<lc::CameraConfiguration> configuration_;
    std::unique_ptr<lc::FrameBufferAllocator> allocator_;
    lc::Stream* stream_ = nullptr;
    std::vector<MappedRegion> regions_;
    std::vector<Slot> slots_;
    std::uint32_t queued_ = 0;  // with libcamera or completed but not yet taken
    BoundedRing<Completion> ring_;
    UniqueFd event_;
    bool connected_ = false;
    StreamFormat format_{};
    SequenceTracker sequence_;
    // Applied on every request (reuse() clears a request's controls).
    std::optional<std::int32_t> exposure_us_;
    std::optional<float> gain_;
    std::int64_t frame_duration_us_ = 0;
    std::optional<lc::Rectangle> crop_;
    std::uint32_t readout_us_ = 0;
};

Expected<std::unique_ptr<lc::CameraConfiguration>> LibcameraCamera::make_configuration(
    const CameraConfig& config, lc::CameraConfiguration::Status& status) {
    // {VideoRecording} converts to 0.0.3's StreamRoles vector and to the
    // Span/initializer_list of later releases alike.
    std::unique_ptr<lc::CameraConfiguration> cfg =
        camera_->generateConfiguration({lc::StreamRole::VideoRecording});
    if (!cfg || cfg->empty()) return fail(StatusCode::kUnsupported, "the camera offers no video stream");
    lc::StreamConfiguration& sc = cfg->at(0);
    // Best format the camera offers for what was asked (as for V4L2: exact,
    // then one with an in-place luma, then a convertible one).
    const std::vector<lc::PixelFormat> offered = sc.formats().pixelformats();
    std::uint32_t want = libcamera_fourcc_for(config.format);
    for (std::uint32_t v4l2 : v4l2_candidates(config.format)) {
        const auto ours = pixel_format_from_v4l2(v4l2);
        if (!ours) continue;
        const std::uint32_t candidate = libcamera_fourcc_for(*ours);
        if (std::any_of(offered.begin(), offered.end(), [&](const lc::PixelFormat& f) {
                return f.fourcc() == candidate && f.modifier() == 0;
            })) {
            want = candidate;
            break;
        }
    }
    sc.pixelFormat = lc::PixelFormat(want);
    if (config.width_px != 0 && config.height_px != 0) sc.size = lc::Size(config.width_px, config.height_px);
    sc.bufferCount = config.buffer_count;
    status = cfg->validate();
    if (status == lc::CameraConfiguration::Invalid)
        return fail(StatusCode::kInvalidArgument, "libcamera rejected " + sc.toString());
    return cfg;
}

Status LibcameraCamera::do_validate(CameraConfig& config, std::vector<std::string>& notes) {
    if (config.roi && (config.roi->width_px == 0 || config.roi->height_px == 0))
        return fail(StatusCode::kInvalidArgument, "roi " + to_string(*config.roi) + " has zero area");
    config.buffer_count = std::clamp<std::uint32_t>(config.buffer_count, 2, 32);
    lc::CameraConfiguration::Status status{};
    auto cfg = make_configuration(config, status);
    if (!cfg) return cfg.status();
    const lc::StreamConfiguration& sc = (*cfg)->at(0);
    const auto format = pixel_format_from_libcamera(sc.pixelFormat.fourcc());
    if (!format || sc.pixelFormat.modifier() != 0)
        return fail(StatusCode::kUnsupported, "libcamera chose " + sc.pixelFormat.toString() +
                                                  ", which emask cannot use (offers " + formats_text(sc) +
                                                  ")");
    if (*format != config.format)
        notes.push_back(std::string("format: the camera has no ") + to_string(config.format) + " (offers " +
                        formats_text(sc) + ")");
    config.format = *format;
    config.width_px = sc.size.width;
    config.height_px = sc.size.height;
    config.buffer_count = std::max<std::uint32_t>(sc.bufferCount, 2);

    const lc::ControlInfoMap& info = camera_->controls();
    if (config.exposure_us) {
        if (const auto* ci = control_info(info, lc::controls::ExposureTime)) {
            auto v = static_cast<std::int32_t>(std::min<std::uint32_t>(*config.exposure_us, 0x7fffffff));
            clamp_to_info(v, *ci);
            config.exposure_us = static_cast<std::uint32_t>(std::max(v, 0));
        } else {
            notes.push_back("exposure_us: the camera has no ExposureTime control");
            config.exposure_us.reset();
        }
    }
    if (config.analogue_gain) {
        if (const auto* ci = control_info(info, lc::controls::AnalogueGain)) {
            clamp_to_info(*config.analogue_gain, *ci);
        } else {
            notes.push_back("analogue_gain: the camera has no AnalogueGain control");
            config.analogue_gain.reset();
        }
    }
    if (config.frame_duration_us != 0) {
        if (const auto* ci = control_info(info, lc::controls::FrameDurationLimits)) {
            // The limits' ControlInfo holds scalar int64 min/max in us.
            std::int64_t d = config.frame_duration_us;
            clamp_to_info(d, *ci);
            config.frame_duration_us = static_cast<std::uint32_t>(std::clamp<std::int64_t>(d, 1, 0xffffffff));
        } else {
            notes.push_back("frame_duration_us: the camera has no FrameDurationLimits control");
            config.frame_duration_us = 0;
        }
    }
    if (config.roi) {
        if (control_info(info, lc::controls::ScalerCrop) == nullptr) {
            notes.push_back("roi: the camera has no ScalerCrop control");
            config.roi.reset();
        } else if (const auto max = camera_->properties().get(lc::properties::ScalerCropMaximum)) {
            config.roi = clamp_rect(*config.roi, RectPx{max->x, max->y, max->width, max->height});
        }
    }
    return Status::ok();
}

Status LibcameraCamera::do_configure(const CameraConfig& config, CameraConfig& applied,
                                     StreamFormat& format) {
    free_buffers();
    lc::CameraConfiguration::Status status{};
    auto made = make_configuration(config, status);
    if (!made) return made.status();
    std::unique_ptr<lc::CameraConfiguration> cfg = std::move(*made);
    lc::StreamConfiguration& sc = cfg->at(0);
    // validate() may still say Adjusted for fields we do not set (colour
    // space, stride); what matters is that ours survived.
    if (sc.size.width != config.width_px || sc.size.height != config.height_px ||
        pixel_format_from_libcamera(sc.pixelFormat.fourcc()) != config.format)
        return fail(StatusCode::kInvalidArgument,
                    "libcamera adjusted the configuration to " + sc.toString() + " (validate() first)");
    if (const int r = camera_->configure(cfg.get()); r < 0)
        return fail(StatusCode::kIo, "configure " + sc.toString() + ": " + errno_text(-r));
    configuration_ = std::move(cfg);
    stream_ = sc.stream();

    auto layout = contiguous_layout(config.format, sc.size.width, sc.size.height, sc.stride,
                                    std::numeric_limits<std::uint32_t>::max());
    if (!layout) return fail(layout.status().code(), layout.status().message());

    allocator_ = std::make_unique<lc::FrameBufferAllocator>(camera_);
    if (const int n = allocator_->allocate(stream_); n < 2) {
        free_buffers();
        return fail(StatusCode::kIo, n < 0 ? "allocate buffers: " + errno_text(-n)
                                           : "libcamera allocated " + std::to_string(n) + " buffers, need 2");
    }
    const auto& buffers = allocator_->buffers(stream_);
    // Planes may share one dmabuf at offsets that need not be page-aligned:
    // map each distinct fd once, whole, and point into it.
    std::map<int, std::size_t> region_of_fd;
    slots_.resize(buffers.size());
    for (std::size_t i = 0; i < buffers.size(); ++i) {
        lc::FrameBuffer* fb = buffers[i].get();
        const std::vector<lc::FrameBuffer::Plane>& planes = fb->planes();
        if (planes.empty() || planes.size() > 3 ||
            (planes.size() != 1 && planes.size() != layout->plane_count)) {
            free_buffers();
            return fail(StatusCode::kProtocol, "buffer " + std::to_string(i) + " has " +
                                                   std::to_string(planes.size()) + " planes for " +
                                                   to_string(config.format));
        }
        Slot& slot = slots_[i];
        for (std::size_t p = 0; p < planes.size(); ++p) {
            const int fd = planes[p].fd.get();
            auto it = region_of_fd.find(fd);
            if (it == region_of_fd.end()) {
                const off_t length = ::lseek(fd, 0, SEEK_END);
                void* addr = length > 0 ? ::mmap(nullptr, static_cast<std::size_t>(length), PROT_READ,
                                                 MAP_SHARED, fd, 0)
                                        : MAP_FAILED;
                if (addr == MAP_FAILED) {
                    const int err = errno;
                    free_buffers();
                    return fail(StatusCode::kIo, "mmap buffer " + std::to_string(i) + ": " + errno_text(err));
                }
                regions_.emplace_back(addr, static_cast<std::size_t>(length));
                it = region_of_fd.emplace(fd, regions_.size() - 1).first;
            }
            const MappedRegion& region = regions_[it->second];
            const std::uint64_t end = static_cast<std::uint64_t>(planes[p].offset) + planes[p].length;
            if (planes[p].offset == lc::FrameBuffer::Plane::kInvalidOffset || end > region.size()) {
                free_buffers();
                return fail(StatusCode::kProtocol, "buffer " + std::to_string(i) + " plane " +
                                                       std::to_string(p) + " lies outside its dmabuf");
            }
            slot.mapped.base[p] = region.data() + planes[p].offset;
            slot.mapped.size_bytes[p] = planes[p].length;
        }
        slot.mapped.count = static_cast<std::uint32_t>(planes.size());
        slot.buffer = fb;
        slot.request = camera_->createRequest(i);
        if (!slot.request || slot.request->addBuffer(stream_, fb) < 0) {
            free_buffers();
            return fail(StatusCode::kIo, "cannot create request " + std::to_string(i));
        }
    }
    // One colour plane per buffer plane: each starts at its own plane.
    if (slots_.front().mapped.count > 1) {
        for (std::uint32_t c = 0; c < layout->plane_count; ++c) {
            layout->planes[c].buffer_plane = c;
            layout->planes[c].offset_bytes = 0;
        }
    }
    for (std::size_t i = 0; i < slots_.size(); ++i) {
        if (Status fit = check_fits(*layout, slots_[i].mapped); !fit) {
            free_buffers();
            return fail(StatusCode::kProtocol, "buffer " + std::to_string(i) + ": " + fit.message());
        }
    }
    event_ = UniqueFd(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC));
    if (!event_) {
        const int err = errno;
        free_buffers();
        return fail(StatusCode::kIo, "eventfd: " + errno_text(err));
    }
    ring_.reset(slots_.size());  // every request fits: a completion can never be lost

    exposure_us_ = config.exposure_us
                       ? std::optional<std::int32_t>(static_cast<std::int32_t>(*config.exposure_us))
                       : std::nullopt;
    gain_ = config.analogue_gain;
    frame_duration_us_ = config.frame_duration_us;
    crop_.reset();
    if (config.roi)
        crop_ =
            lc::Rectangle(config.roi->x_px, config.roi->y_px, config.roi->width_px, config.roi->height_px);
    readout_us_ = config.readout_us;

    layout->buffer_count = static_cast<std::uint32_t>(slots_.size());
    layout->device_fourcc = sc.pixelFormat.fourcc();
    applied.buffer_count = layout->buffer_count;
    format_ = *layout;
    format = *layout;
    return Status::ok();
}

void LibcameraCamera::set_request_controls(lc::ControlList& list) const {
    const lc::ControlInfoMap& info = camera_->controls();
    if (exposure_us_) {
        if (control_info(info, lc::controls::AeEnable)) list.set(lc::controls::AeEnable, false);
        list.set(lc::controls::ExposureTime, *exposure_us_);
    }
    if (gain_) list.set(lc::controls::AnalogueGain, *gain_);
    if (frame_duration_us_ != 0) {
        const std::int64_t d = frame_duration_us_;
        list.set(lc::controls::FrameDurationLimits, {d, d});
    }
    if (crop_) list.set(lc::controls::ScalerCrop, *crop_);
}

Status LibcameraCamera::queue(std::uint32_t slot) {
    lc::Request* request = slots_[slot].request.get();
    request->reuse(lc::Request::ReuseBuffers);  // clears controls and metadata
    set_request_controls(request->controls());
    if (const int r = camera_->queueRequest(request); r < 0)
        return fail(StatusCode::kIo, "queueRequest: " + errno_text(-r));
    slots_[slot].state = SlotState::kQueued;
    ++queued_;
    return Status::ok();
}

void LibcameraCamera::on_request_completed(lc::Request* request) {
    (void)ring_.push(Completion{static_cast<std::uint32_t>(request->cookie()),
                                request->status() == lc::Request::RequestCancelled});
    const std::uint64_t one = 1;
    (void)!::write(event_.get(), &one, sizeof one);
}

Status LibcameraCamera::do_start() {
    ring_.reset(slots_.size());
    camera_->requestCompleted.connect(this, &LibcameraCamera::on_request_completed);
    connected_ = true;
    lc::ControlList controls(camera_->controls());
    set_request_controls(controls);
    if (const int r = camera_->start(&controls); r < 0) {
        camera_->requestCompleted.disconnect(this);
        connected_ = false;
        return fail(StatusCode::kIo, "start: " + errno_text(-r));
    }
    sequence_.reset();
    for (std::uint32_t i = 0; i < slots_.size(); ++i) {
        if (slots_[i].state != SlotState::kIdle) continue;
        if (Status s = queue(i); !s) {
            (void)do_stop();
            return s;
        }
    }
    return Status::ok();
}

Expected<Frame> LibcameraCamera::do_next_frame(std::chrono::milliseconds timeout) {
    const MonotonicUs deadline_us = monotonic_now_us() + static_cast<MonotonicUs>(timeout.count()) * 1000U;
    for (;;) {
        count_dropped(ring_.take_overflows());
        if (const auto done = ring_.pop()) {
            if (done->slot >= slots_.size())
                return fail(StatusCode::kProtocol, "completion for unknown request");
            Slot& slot = slots_[done->slot];
            if (queued_ > 0) --queued_;
            slot.state = SlotState::kIdle;
            if (done->cancelled) continue;
            const lc::FrameMetadata& fm = slot.buffer->metadata();
            if (fm.status != lc::FrameMetadata::FrameSuccess) {
                count_error_buffer();
                if (Status s = queue(done->slot); !s) {
                    count_requeue_failure();
                    return s;
                }
                continue;
            }
            const lc::ControlList& md = slot.request->metadata();
            const SequenceTracker::Step step = sequence_.next(fm.sequence);
            FrameMeta meta;
            meta.sequence = step.sequence;
            meta.dropped_before = step.dropped_before;
            const auto exposure = md.get(lc::controls::ExposureTime);
            const auto gain = md.get(lc::controls::AnalogueGain);
            meta.exposure_us = exposure ? static_cast<std::uint32_t>(std::max(*exposure, 0))
                                        : static_cast<std::uint32_t>(exposure_us_.value_or(0));
            meta.analogue_gain = gain ? *gain : gain_.value_or(0.0F);
            StampedExposure se;
            se.exposure_us = meta.exposure_us;
            se.readout_us = readout_us_;
            // SensorTimestamp: documented as the start of exposure of the
            // first row; pipelines deliver it on CLOCK_MONOTONIC (the V4L2
            // buffer time), not the documented BOOTTIME: see docs/drivers.md.
            if (const auto sensor_ns = md.get(lc::controls::SensorTimestamp)) {
                se.timestamp_us = static_cast<MonotonicUs>(std::max<std::int64_t>(*sensor_ns, 0)) / 1000U;
                se.source = TimestampSource::kStartOfExposure;
            } else {
                se.timestamp_us = fm.timestamp / 1000U;
                se.source = TimestampSource::kEndOfFrame;
            }
            meta.device_time_us = se.timestamp_us;
            meta.timestamp_source = se.source;
            meta.mid_exposure_us = mid_exposure_us(se);
            slot.state = SlotState::kHeld;
            return make_frame(done->slot, make_view(format_, slot.mapped), meta);
        }
        // Clear the wakeups, then look once more: a completion pushed before
        // the read is in the ring, one pushed after it wakes the poll. So
        // wait_fd() never stays readable with nothing to take.
        std::uint64_t wakeups = 0;
        (void)!::read(event_.get(), &wakeups, sizeof wakeups);
        if (ring_.size() != 0) continue;
        if (queued_ == 0)
            return fail(StatusCode::kBusy,
                        "all " + std::to_string(slots_.size()) +
                            " buffers are held by the application (release frames sooner)");
        const MonotonicUs now = monotonic_now_us();
        if (now >= deadline_us)
            return fail(StatusCode::kTimeout, "no frame within " + std::to_string(timeout.count()) + " ms");
        pollfd p{event_.get(), POLLIN, 0};
        const int n = ::poll(&p, 1, static_cast<int>((deadline_us - now + 999U) / 1000U));
        if (n < 0 && errno != EINTR) return fail(StatusCode::kIo, "poll: " + errno_text(errno));
    }
}

Status LibcameraCamera::do_set_exposure(std::uint32_t exposure_us, std::optional<float> analogue_gain,
                                        CameraConfig& active) {
    const lc::ControlInfoMap& info = camera_->controls();
    const auto* ei = control_info(info, lc::controls::ExposureTime);
    if (ei == nullptr) return fail(StatusCode::kUnsupported, "the camera has no ExposureTime control");
    auto e = static_cast<std::int32_t>(std::min<std::uint32_t>(exposure_us, 0x7fffffff));
    clamp_to_info(e, *ei);
    if (analogue_gain) {
        const auto* gi = control_info(info, lc::controls::AnalogueGain);
        if (gi == nullptr) return fail(StatusCode::kUnsupported, "the camera has no AnalogueGain control");
        float g = *analogue_gain;
        clamp_to_info(g, *gi);
        gain_ = g;
        active.analogue_gain = g;
    }
    // Taken up by each request as it is requeued.
    exposure_us_ = e;
    active.exposure_us = static_cast<std::uint32_t>(std::max(e, 0));
    return Status::ok();
}

Status LibcameraCamera::do_stop() {
    Status s;
    // Synchronous: every queued request comes back (RequestCancelled)
    // through on_request_completed before stop() returns.
    if (const int r = camera_->stop(); r < 0) s = fail(StatusCode::kIo, "stop: " + errno_text(-r));
    if (connected_) camera_->requestCompleted.disconnect(this);
    connected_ = false;
    while (const auto done = ring_.pop()) {
        if (done->slot < slots_.size() && slots_[done->slot].state == SlotState::kQueued)
            slots_[done->slot].state = SlotState::kIdle;
    }
    for (Slot& slot : slots_) {
        if (slot.state == SlotState::kQueued) slot.state = SlotState::kIdle;  // libcamera holds none now
    }
    queued_ = 0;
    return s;
}

void LibcameraCamera::do_release(std::uint32_t slot) noexcept {
    if (slot >= slots_.size() || slots_[slot].state != SlotState::kHeld) return;
    slots_[slot].state = SlotState::kIdle;
    if (!streaming()) return;
    if (Status s = queue(slot); !s) count_requeue_failure();
}

void LibcameraCamera::free_buffers() noexcept {
    slots_.clear();  // requests first: they point at the buffers
    regions_.clear();
    if (allocator_ && stream_ != nullptr) (void)allocator_->free(stream_);
    allocator_.reset();
    event_.reset();
    queued_ = 0;
}

}  // namespace

std::uint32_t libcamera_fourcc_for(PixelFormat format) noexcept {
    switch (format) {
        case PixelFormat::kMono8: return lc::formats::R8.fourcc();
        case PixelFormat::kMono16: return kR16;
        case PixelFormat::kRgb888: return lc::formats::BGR888.fourcc();  // bytes R,G,B (DRM naming)
        case PixelFormat::kBgr888: return lc::formats::RGB888.fourcc();  // bytes B,G,R
        case PixelFormat::kYuyv: return lc::formats::YUYV.fourcc();
        case PixelFormat::kYuv420: return lc::formats::YUV420.fourcc();
        case PixelFormat::kNv12: return lc::formats::NV12.fourcc();
    }
    return 0;
}

std::optional<PixelFormat> pixel_format_from_libcamera(std::uint32_t fourcc) noexcept {
    for (PixelFormat f :
         {PixelFormat::kMono8, PixelFormat::kMono16, PixelFormat::kRgb888, PixelFormat::kBgr888,
          PixelFormat::kYuyv, PixelFormat::kYuv420, PixelFormat::kNv12}) {
        if (libcamera_fourcc_for(f) == fourcc) return f;
    }
    return std::nullopt;
}

Expected<std::unique_ptr<Camera>> open_libcamera_camera(const DeviceUrl& url, std::string_view config_key) {
    const std::string where =
        "camera: cannot open " + url.text + (config_key.empty() ? "" : " (" + std::string(config_key) + ")");
    const std::string name = camera_name(url);
    if (name.empty())
        return Status(StatusCode::kInvalidArgument,
                      where + ": expected libcamera:<index> or libcamera:<camera id>");
    auto manager = shared_manager();
    if (!manager) return Status(manager.status().code(), where + ": " + manager.status().message());
    auto camera = find_camera(**manager, name);
    if (!camera) return Status(camera.status().code(), where + ": " + camera.status().message());
    if (const int r = (*camera)->acquire(); r < 0) {
        if (r == -EBUSY)
            return Status(StatusCode::kBusy, where + ": libcamera: camera '" + name +
                                                 "' is in use (another emaskd, rpicam-* or cam process?)");
        return Status(StatusCode::kIo, where + ": libcamera: acquire: " + errno_text(-r));
    }
    std::unique_ptr<Camera> cam = std::make_unique<LibcameraCamera>(url.text, std::string(config_key),
                                                                    std::move(*manager), std::move(*camera));
    return cam;
}

Expected<std::vector<CameraInfo>> list_libcamera_cameras(std::string_view device) {
    auto manager = shared_manager();
    if (!manager) return manager.status();
    std::vector<std::shared_ptr<lc::Camera>> cameras = (*manager)->cameras();
    std::vector<CameraInfo> out;
    for (std::size_t i = 0; i < cameras.size(); ++i) {
        const std::shared_ptr<lc::Camera>& cam = cameras[i];
        if (!device.empty() && device != std::to_string(i) && device != cam->id()) continue;
        CameraInfo info;
        info.url = "libcamera:" + std::to_string(i);
        const auto model = cam->properties().get(lc::properties::Model);
        info.description = model ? *model : std::string("(unknown model)");
        info.details.push_back("id: " + cam->id());
        if (auto cfg = cam->generateConfiguration({lc::StreamRole::VideoRecording}); cfg && !cfg->empty())
            info.details.push_back("formats: " + formats_text(cfg->at(0)));
        std::string controls;
        for (const auto& [id, ci] : cam->controls()) {
            const std::string& n = id->name();
            if (n == "ExposureTime" || n == "AnalogueGain" || n == "FrameDurationLimits" || n == "ScalerCrop")
                controls += (controls.empty() ? "" : "; ") + n + " " + ci.toString();
        }
        info.details.push_back("controls: " + (controls.empty()
                                                   ? std::string("none of ExposureTime, "
                                                                 "AnalogueGain, FrameDurationLimits, "
                                                                 "ScalerCrop")
                                                   : controls));
        out.push_back(std::move(info));
    }
    if (!device.empty() && out.empty()) {
        auto missing = find_camera(**manager, std::string(device));
        return Status(StatusCode::kNotFound,
                      "camera: libcamera:" + std::string(device) + ": " +
                          (missing ? std::string("not listed") : missing.status().message()));
    }
    return out;
}

}  // namespace emask::drivers::camera_internal
