// Camera: the device class that delivers frames to the tracker.
//
// One interface, several backends chosen at run time by URL scheme
// (docs/drivers.md):
//
//   v4l2:/dev/videoN        a V4L2 capture node (MMAP streaming)
//   libcamera:<index|id>    a libcamera camera (Raspberry Pi CSI sensors)
//   simcam:PATH             frames from emask-sim's virtual camera over a Unix
//                           socket, in shared memory (docs/sim/camera.md)
//
// Life cycle (libcamera-style, checked at the top of every verb; a verb in
// the wrong state returns kBadState and changes nothing):
//
//   open_camera() -> kOpen --configure()--> kConfigured --start()--> kStreaming
//                                ^  (reconfigure)  |  ^                  |
//                                +-----------------+  +-----stop()-------+
//
// Frames are never copied: a Frame is a move-only handle on a buffer the
// driver filled (mmap'ed V4L2 buffer, libcamera dmabuf, simcam memfd). Releasing it (or
// destroying it) hands the buffer back to the driver. Every Frame must be
// released before its Camera is destroyed.
#pragma once

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "emask/drivers/clock.hpp"
#include "emask/drivers/device_url.hpp"
#include "emask/drivers/status.hpp"

namespace emask::drivers {

// Pixel layouts, named by their byte order in memory (libcamera names some
// of them the other way round, after DRM: see the mapping in docs/drivers.md).
enum class PixelFormat : std::uint8_t {
    kMono8,   // 8-bit luma                       (V4L2 GREY, libcamera R8)
    kMono16,  // 16-bit luma, little-endian       (V4L2 Y16, libcamera R16)
    kRgb888,  // bytes R, G, B                    (V4L2 RGB24, libcamera BGR888)
    kBgr888,  // bytes B, G, R                    (V4L2 BGR24, libcamera RGB888)
    kYuyv,    // packed 4:2:2, bytes Y0 U Y1 V    (YUYV)
    kYuv420,  // planar 4:2:0: Y, U, V planes     (V4L2 YUV420/YUV420M, libcamera YUV420)
    kNv12,    // Y plane, interleaved UV 4:2:0    (NV12/NV12M)
};

// "mono8", "mono16", "rgb888", "bgr888", "yuyv", "yuv420", "nv12".
const char* to_string(PixelFormat format) noexcept;
std::optional<PixelFormat> pixel_format_from_string(std::string_view name) noexcept;
// Number of colour planes (1 for packed formats, 2 for NV12, 3 for YUV420).
std::uint32_t plane_count(PixelFormat format) noexcept;
// True when the format holds an 8-bit luma the tracker can read in place.
bool has_luma8(PixelFormat format) noexcept;

// A rectangle on the sensor, in sensor pixels (V4L2 crop or libcamera
// ScalerCrop coordinates).
struct RectPx {
    std::int32_t x_px = 0;
    std::int32_t y_px = 0;
    std::uint32_t width_px = 0;
    std::uint32_t height_px = 0;
    friend bool operator==(const RectPx&, const RectPx&) = default;
};

// What the caller asks for. validate() rewrites it into what the device will
// actually do; configure() applies a config that validates unchanged.
struct CameraConfig {
    std::uint32_t width_px = 0;   // 0: the device's current/default size
    std::uint32_t height_px = 0;  // 0: the device's current/default size
    PixelFormat format = PixelFormat::kMono8;
    std::uint32_t frame_duration_us = 0;       // 1 / frame rate; 0: device default
    std::optional<std::uint32_t> exposure_us;  // manual exposure; none: device auto/default
    // Analogue gain. libcamera: a multiplier (1.0 = unity). V4L2: the
    // driver's own units of V4L2_CID_ANALOGUE_GAIN or V4L2_CID_GAIN (they
    // are device-specific; see docs/drivers.md). None: device default.
    std::optional<float> analogue_gain;
    std::optional<RectPx> roi;  // sensor crop; none: the full (default) crop
    std::uint32_t buffer_count = 4;
    // Sensor readout time, used to move end-of-frame timestamps back to
    // mid-exposure. 0: unknown (calibrate per sensor mode).
    std::uint32_t readout_us = 0;
    friend bool operator==(const CameraConfig&, const CameraConfig&) = default;
};

enum class ConfigStatus : std::uint8_t { kValid, kAdjusted };

struct ValidateResult {
    ConfigStatus status = ConfigStatus::kValid;
    // One line per adjustment or limitation, e.g. "width_px 1000 -> 1024",
    // "exposure_us: no exposure control on this device".
    std::vector<std::string> notes;
};

// Where one colour plane lives inside a driver buffer.
struct PlaneLayout {
    std::uint32_t buffer_plane = 0;  // which memory plane (V4L2 MPLANE / libcamera plane)
    std::uint32_t offset_bytes = 0;  // from the start of that memory plane
    std::uint32_t stride_bytes = 0;
    std::uint32_t size_bytes = 0;
    friend bool operator==(const PlaneLayout&, const PlaneLayout&) = default;
};

// The negotiated stream, valid from configure() on.
struct StreamFormat {
    PixelFormat format = PixelFormat::kMono8;
    std::uint32_t width_px = 0;
    std::uint32_t height_px = 0;
    std::uint32_t plane_count = 0;
    std::array<PlaneLayout, 3> planes{};
    std::uint32_t buffer_count = 0;   // buffers the driver actually allocated
    std::uint32_t device_fourcc = 0;  // the backend's own format code, for messages
    friend bool operator==(const StreamFormat&, const StreamFormat&) = default;
};

// A read-only view of one colour plane.
struct PlaneView {
    const std::uint8_t* data = nullptr;
    std::uint32_t stride_bytes = 0;
    std::size_t size_bytes = 0;  // readable bytes from data
};

// The 8-bit luma of a frame, read in place: pixel (x, y) is at
// data[y * stride_bytes + x * step_bytes] (step 2 for YUYV, else 1).
struct LumaView {
    const std::uint8_t* data = nullptr;
    std::uint32_t width_px = 0;
    std::uint32_t height_px = 0;
    std::uint32_t stride_bytes = 0;
    std::uint32_t step_bytes = 1;
    std::uint8_t at(std::uint32_t x_px, std::uint32_t y_px) const noexcept {
        return data[static_cast<std::size_t>(y_px) * stride_bytes +
                    static_cast<std::size_t>(x_px) * step_bytes];
    }
};

struct FrameView {
    PixelFormat format = PixelFormat::kMono8;
    std::uint32_t width_px = 0;
    std::uint32_t height_px = 0;
    std::uint32_t plane_count = 0;
    std::array<PlaneView, 3> planes{};
    // The luma plane without copying; none for mono16/RGB/BGR.
    std::optional<LumaView> luma8() const noexcept;
};

// How the device stamped the buffer.
enum class TimestampSource : std::uint8_t {
    kStartOfExposure,  // V4L2 TSTAMP_SRC_SOE; libcamera SensorTimestamp
    kEndOfFrame,       // V4L2 TSTAMP_SRC_EOF (last pixel received)
    kReceiveTime,      // no usable device time: the dequeue time (an upper bound)
};
const char* to_string(TimestampSource source) noexcept;

struct FrameMeta {
    std::uint64_t sequence = 0;       // the device's frame counter, widened to 64 bits
    MonotonicUs mid_exposure_us = 0;  // middle of the first row's exposure (docs/drivers.md)
    MonotonicUs device_time_us = 0;   // the device's own timestamp, as reported
    TimestampSource timestamp_source = TimestampSource::kReceiveTime;
    std::uint32_t exposure_us = 0;     // exposure actually used; 0: unknown
    float analogue_gain = 0.0F;        // gain actually used (units as CameraConfig); 0: unknown
    std::uint32_t dropped_before = 0;  // frames lost between the previous frame and this one
};

// Backends hand buffers back through this when a Frame is released.
class FrameReleaser {
public:
    virtual void release_frame(std::uint32_t slot) noexcept = 0;

protected:
    ~FrameReleaser() = default;
};

// A filled driver buffer, lent to the caller. Move-only; the destructor
// (or release()) returns the buffer to the driver.
class Frame {
public:
    Frame() = default;
    // For backends: `slot` identifies the buffer to `owner`.
    Frame(FrameReleaser* owner, std::uint32_t slot, const FrameView& view, const FrameMeta& meta) noexcept
        : owner_(owner), slot_(slot), view_(view), meta_(meta) {}
    ~Frame() { release(); }
    Frame(const Frame&) = delete;
    Frame& operator=(const Frame&) = delete;
    Frame(Frame&& other) noexcept;
    Frame& operator=(Frame&& other) noexcept;

    bool valid() const noexcept { return owner_ != nullptr; }
    explicit operator bool() const noexcept { return valid(); }
    // Precondition: valid(). The pixels stay readable until release().
    const FrameView& view() const noexcept { return view_; }
    const FrameMeta& meta() const noexcept { return meta_; }
    // Returns the buffer to the driver now; the view becomes invalid.
    void release() noexcept;

private:
    FrameReleaser* owner_ = nullptr;
    std::uint32_t slot_ = 0;
    FrameView view_{};
    FrameMeta meta_{};
};

enum class CameraState : std::uint8_t { kOpen, kConfigured, kStreaming };
const char* to_string(CameraState state) noexcept;

struct CameraStats {
    std::uint64_t frames_delivered = 0;  // frames returned by next_frame()
    std::uint64_t frames_dropped = 0;    // sequence gaps plus frames the backend had to discard
    std::uint64_t error_buffers = 0;     // buffers the driver flagged as corrupt (requeued)
    std::uint64_t requeue_failures = 0;  // buffers that could not be handed back to the driver
};

// One camera. Not thread-safe: one thread drives it (the frame loop).
class Camera : private FrameReleaser {
public:
    virtual ~Camera() = default;
    Camera(const Camera&) = delete;
    Camera& operator=(const Camera&) = delete;

    const std::string& url() const noexcept { return url_; }
    CameraState state() const noexcept { return state_; }

    // Rewrites `config` into what the device will do and says what changed.
    // States: kOpen, kConfigured (kBadState while streaming).
    // Errors: kInvalidArgument (nothing usable, e.g. a zero-area ROI),
    // kUnsupported (no usable pixel format), kIo/kDisconnected (device).
    Expected<ValidateResult> validate(CameraConfig& config);

    // Applies `config`, which must validate unchanged (else kInvalidArgument
    // listing the adjustments: call validate() first). Allocates and maps the
    // buffers. States: kOpen, kConfigured; kBusy while frames are held.
    Status configure(const CameraConfig& config);
    // What the device is actually doing (read back after configure()) and the
    // buffer layout. Meaningful in kConfigured and kStreaming.
    const CameraConfig& active_config() const noexcept { return active_; }
    const StreamFormat& stream_format() const noexcept { return format_; }

    // Queues the free buffers and starts streaming. State: kConfigured.
    Status start();

    // The next frame, waiting at most `timeout`. State: kStreaming.
    // Errors: kTimeout (no frame in time), kBusy (every buffer is held by
    // the caller), kDisconnected (device gone), kIo.
    Expected<Frame> next_frame(std::chrono::milliseconds timeout);

    // Changes exposure/gain for later frames (the sensor applies it a few
    // frames later; FrameMeta says what each frame used where the device
    // reports it). States: kConfigured, kStreaming. Values are clamped as in
    // validate(); kUnsupported when the device has no such control.
    Status set_exposure(std::uint32_t exposure_us, std::optional<float> analogue_gain);

    // Stops streaming; held frames stay readable until released. States:
    // kStreaming (-> kConfigured); a no-op in kConfigured; kBadState in kOpen.
    Status stop();

    CameraStats stats() const noexcept { return stats_; }
    std::size_t frames_held() const noexcept { return frames_held_; }
    // A descriptor that becomes readable when a frame may be ready, for the
    // firmware's poll loop (then call next_frame(0ms)); -1 when not streaming.
    int wait_fd() const noexcept;

protected:
    Camera(std::string url, std::string config_key)
        : url_(std::move(url)), config_key_(std::move(config_key)) {}

    const std::string& config_key() const noexcept { return config_key_; }
    // "camera: v4l2:/dev/video0 (camera.device): " for messages.
    std::string context() const;

    // Backend verbs, called by the public ones after the state checks.
    // do_validate adjusts `config` and may add notes explaining why.
    virtual Status do_validate(CameraConfig& config, std::vector<std::string>& notes) = 0;
    // Applies a validated config; fills `applied` (read back) and `format`.
    virtual Status do_configure(const CameraConfig& config, CameraConfig& applied, StreamFormat& format) = 0;
    virtual Status do_start() = 0;
    // Returns a frame (via make_frame) or an error; never waits past `timeout`.
    virtual Expected<Frame> do_next_frame(std::chrono::milliseconds timeout) = 0;
    virtual Status do_set_exposure(std::uint32_t exposure_us, std::optional<float> analogue_gain,
                                   CameraConfig& active) = 0;
    virtual Status do_stop() = 0;
    virtual int do_wait_fd() const noexcept = 0;
    // The buffer in `slot` is back from the caller; requeue it if streaming.
    virtual void do_release(std::uint32_t slot) noexcept = 0;

    // For backends: wraps a filled buffer and counts it in the stats.
    Frame make_frame(std::uint32_t slot, const FrameView& view, const FrameMeta& meta) noexcept;
    void count_error_buffer() noexcept { ++stats_.error_buffers; }
    void count_dropped(std::uint64_t frames) noexcept { stats_.frames_dropped += frames; }
    void count_requeue_failure() noexcept { ++stats_.requeue_failures; }
    bool streaming() const noexcept { return state_ == CameraState::kStreaming; }

private:
    void release_frame(std::uint32_t slot) noexcept final;
    Status bad_state(const char* verb, const char* allowed) const;

    std::string url_;
    std::string config_key_;
    CameraState state_ = CameraState::kOpen;
    CameraConfig active_{};
    StreamFormat format_{};
    CameraStats stats_{};
    std::size_t frames_held_ = 0;
};

// Opens the camera a board-config URL names (see the schemes above).
// `config_key` names where the URL came from (e.g. "camera.device") for
// messages. Errors: kInvalidArgument (unknown scheme: the message lists the
// known ones; bad URL fields), kNotFound (no such device/camera, naming it and
// the key), kPermission, kBusy (in use), kUnsupported (not a capture device).
Expected<std::unique_ptr<Camera>> open_camera(const DeviceUrl& url, std::string_view config_key);

struct CameraInfo {
    std::string url;                   // what to put in the board config
    std::string description;           // driver/card or model
    std::vector<std::string> details;  // formats, sizes, controls
};

// Cameras one backend can see. `scheme` is "v4l2", "libcamera" or "simcam";
// `device` narrows to one device (a /dev/videoN path, a libcamera index or
// id, a simcam socket path), empty for all (simcam: none, sockets cannot be
// discovered). Errors: kInvalidArgument (unknown scheme), kNotFound (`device`
// given but absent), kIo.
Expected<std::vector<CameraInfo>> list_cameras(std::string_view scheme, std::string_view device = {});

// The schemes open_camera() knows, for help texts and messages.
std::vector<std::string_view> camera_schemes();

}  // namespace emask::drivers
