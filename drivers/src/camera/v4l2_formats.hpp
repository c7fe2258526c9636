// The pure half of the V4L2 backend: fourcc mapping, capability and format
// negotiation checks, timestamp flags, control unit conversions, frame
// interval choice. No ioctls here; unit-tested in tests/drivers/camera/.
#pragma once

#include <linux/videodev2.h>

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "emask/drivers/camera.hpp"

namespace emask::drivers::camera_internal {

// "GREY", "Y16 ", ... for messages (non-printable bytes as '?').
std::string fourcc_to_string(std::uint32_t fourcc);

// The V4L2 fourcc of a format (contiguous variant: NV12, YUV420).
std::uint32_t v4l2_fourcc_for(PixelFormat format) noexcept;
// Maps back; also NV12M/YUV420M (separate memory planes). None: a format
// emask does not use.
std::optional<PixelFormat> pixel_format_from_v4l2(std::uint32_t fourcc) noexcept;

// The fourccs to try for `wanted`, best first: the exact format, then ones
// that still give the caller what it needs (8-bit luma in place for mono8,
// something convertible for rgb).
std::vector<std::uint32_t> v4l2_candidates(PixelFormat wanted);
// The first candidate the device offers. None: nothing usable.
std::optional<std::uint32_t> choose_v4l2_fourcc(PixelFormat wanted, std::span<const std::uint32_t> offered);

struct V4l2CaptureType {
    std::uint32_t buf_type = 0;  // V4L2_BUF_TYPE_VIDEO_CAPTURE or _MPLANE
    bool multiplanar = false;
};
// From VIDIOC_QUERYCAP: uses device_caps when V4L2_CAP_DEVICE_CAPS is set.
// Prefers single-planar when both are offered. Errors: kUnsupported (no
// video capture, or no streaming I/O) with the capabilities in the message.
Expected<V4l2CaptureType> check_v4l2_caps(const v4l2_capability& cap);

// The negotiated layout from the v4l2_format S_FMT/G_FMT/TRY_FMT returned,
// using the driver's bytesperline and sizeimage. Errors: kUnsupported (a
// fourcc emask does not use), kProtocol (sizes that cannot hold the frame).
Expected<StreamFormat> stream_format_from_v4l2(const v4l2_format& fmt);

struct V4l2Timestamp {
    bool monotonic = false;  // V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC
    TimestampSource source = TimestampSource::kEndOfFrame;
};
// V4L2_BUF_FLAG_TIMESTAMP_* type and V4L2_BUF_FLAG_TSTAMP_SRC_* source.
// Anything but MONOTONIC (UNKNOWN, COPY) cannot be compared with our clock.
V4l2Timestamp classify_v4l2_timestamp(std::uint32_t buffer_flags) noexcept;

// V4L2_CID_EXPOSURE_ABSOLUTE counts 100 us units.
constexpr std::uint32_t kV4l2ExposureUnitUs = 100;
std::int64_t exposure_us_to_v4l2(std::uint32_t exposure_us) noexcept;  // rounded to nearest
std::uint32_t v4l2_to_exposure_us(std::int64_t units) noexcept;

// Clamps to [min, max] and rounds to the nearest min + k*step.
std::int64_t clamp_to_control(std::int64_t value, std::int64_t min, std::int64_t max,
                              std::int64_t step) noexcept;

// Frame intervals from VIDIOC_ENUM_FRAMEINTERVALS, as durations in us.
struct FrameIntervals {
    bool discrete = true;
    std::vector<std::uint32_t> durations_us;            // discrete
    std::uint32_t min_us = 0, max_us = 0, step_us = 0;  // stepwise/continuous
};
// The duration the device can do that is nearest `wanted_us`.
std::uint32_t choose_frame_duration_us(std::uint32_t wanted_us, const FrameIntervals& intervals) noexcept;
// numerator/denominator seconds -> us, rounded; 0 for a zero denominator.
std::uint32_t fraction_to_us(std::uint32_t numerator, std::uint32_t denominator) noexcept;

// The V4L2 timeperframe for a duration in us: the fraction a device lists
// whose rounding gives exactly `us` (1/N s, or 1001/(1000*N) s for the NTSC
// rates), else us/1000000. Drivers with a list of intervals pick the first
// one no longer than the request, so 33333/1000000 (just under 1/30 s)
// would get 1/40 s; 1/30 gets 1/30.
struct TimePerFrame {
    std::uint32_t numerator = 0;
    std::uint32_t denominator = 1;
};
TimePerFrame time_per_frame_for_us(std::uint32_t us) noexcept;

// Clamps `roi` into `bounds` (keeps its size where it fits, else shrinks).
RectPx clamp_rect(const RectPx& roi, const RectPx& bounds) noexcept;

}  // namespace emask::drivers::camera_internal
