#include "camera/v4l2_formats.hpp"

#include <algorithm>
#include <cstdio>
#include <limits>

#include "camera/plane_layout.hpp"

namespace emask::drivers::camera_internal {

std::string fourcc_to_string(std::uint32_t fourcc) {
    std::string s(4, ' ');
    for (int i = 0; i < 4; ++i) {
        const char c = static_cast<char>((fourcc >> (8 * i)) & 0xffU);
        s[static_cast<std::size_t>(i)] = (c >= 0x20 && c < 0x7f) ? c : '?';
    }
    return s;
}

std::uint32_t v4l2_fourcc_for(PixelFormat format) noexcept {
    switch (format) {
        case PixelFormat::kMono8: return V4L2_PIX_FMT_GREY;
        case PixelFormat::kMono16: return V4L2_PIX_FMT_Y16;
        case PixelFormat::kRgb888: return V4L2_PIX_FMT_RGB24;
        case PixelFormat::kBgr888: return V4L2_PIX_FMT_BGR24;
        case PixelFormat::kYuyv: return V4L2_PIX_FMT_YUYV;
        case PixelFormat::kYuv420: return V4L2_PIX_FMT_YUV420;
        case PixelFormat::kNv12: return V4L2_PIX_FMT_NV12;
    }
    return 0;
}

std::optional<PixelFormat> pixel_format_from_v4l2(std::uint32_t fourcc) noexcept {
    switch (fourcc) {
        case V4L2_PIX_FMT_GREY: return PixelFormat::kMono8;
        case V4L2_PIX_FMT_Y16: return PixelFormat::kMono16;
        case V4L2_PIX_FMT_RGB24: return PixelFormat::kRgb888;
        case V4L2_PIX_FMT_BGR24: return PixelFormat::kBgr888;
        case V4L2_PIX_FMT_YUYV: return PixelFormat::kYuyv;
        case V4L2_PIX_FMT_YUV420:
        case V4L2_PIX_FMT_YUV420M: return PixelFormat::kYuv420;
        case V4L2_PIX_FMT_NV12:
        case V4L2_PIX_FMT_NV12M: return PixelFormat::kNv12;
        default: return std::nullopt;
    }
}

std::vector<std::uint32_t> v4l2_candidates(PixelFormat wanted) {
    constexpr std::uint32_t kLuma[] = {V4L2_PIX_FMT_GREY,  V4L2_PIX_FMT_NV12,    V4L2_PIX_FMT_YUV420,
                                       V4L2_PIX_FMT_NV12M, V4L2_PIX_FMT_YUV420M, V4L2_PIX_FMT_YUYV};
    std::vector<std::uint32_t> out;
    switch (wanted) {
        case PixelFormat::kMono8: out.assign(std::begin(kLuma), std::end(kLuma)); break;
        case PixelFormat::kMono16:
            out.push_back(V4L2_PIX_FMT_Y16);
            out.insert(out.end(), std::begin(kLuma), std::end(kLuma));
            break;
        case PixelFormat::kRgb888:
        case PixelFormat::kBgr888:
            out = {v4l2_fourcc_for(wanted),
                   wanted == PixelFormat::kRgb888 ? V4L2_PIX_FMT_BGR24 : V4L2_PIX_FMT_RGB24,
                   V4L2_PIX_FMT_YUYV,
                   V4L2_PIX_FMT_NV12,
                   V4L2_PIX_FMT_YUV420,
                   V4L2_PIX_FMT_NV12M,
                   V4L2_PIX_FMT_YUV420M};
            break;
        case PixelFormat::kYuyv:
        case PixelFormat::kYuv420:
        case PixelFormat::kNv12:
            out.push_back(v4l2_fourcc_for(wanted));
            if (wanted == PixelFormat::kYuv420) out.push_back(V4L2_PIX_FMT_YUV420M);
            if (wanted == PixelFormat::kNv12) out.push_back(V4L2_PIX_FMT_NV12M);
            for (std::uint32_t f : kLuma) {
                if (std::find(out.begin(), out.end(), f) == out.end()) out.push_back(f);
            }
            break;
    }
    return out;
}

std::optional<std::uint32_t> choose_v4l2_fourcc(PixelFormat wanted, std::span<const std::uint32_t> offered) {
    for (std::uint32_t candidate : v4l2_candidates(wanted)) {
        if (std::find(offered.begin(), offered.end(), candidate) != offered.end()) return candidate;
    }
    return std::nullopt;
}

Expected<V4l2CaptureType> check_v4l2_caps(const v4l2_capability& cap) {
    const std::uint32_t caps =
        (cap.capabilities & V4L2_CAP_DEVICE_CAPS) != 0 ? cap.device_caps : cap.capabilities;
    char hex[16];
    std::snprintf(hex, sizeof hex, "0x%08x", caps);
    const bool single = (caps & V4L2_CAP_VIDEO_CAPTURE) != 0;
    const bool multi = (caps & V4L2_CAP_VIDEO_CAPTURE_MPLANE) != 0;
    if (!single && !multi)
        return Status(StatusCode::kUnsupported,
                      std::string("not a V4L2 capture device (device capabilities ") + hex +
                          " lack VIDEO_CAPTURE; a metadata or output node? v4l2-ctl --list-devices)");
    if ((caps & V4L2_CAP_STREAMING) == 0)
        return Status(StatusCode::kUnsupported,
                      std::string("the V4L2 device has no streaming I/O (capabilities ") + hex +
                          "; read()-only devices are not supported)");
    if (single) return V4l2CaptureType{V4L2_BUF_TYPE_VIDEO_CAPTURE, false};
    return V4l2CaptureType{V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE, true};
}

namespace {

Status unusable_fourcc(std::uint32_t fourcc) {
    return Status(StatusCode::kUnsupported,
                  "the device chose pixel format " + fourcc_to_string(fourcc) + ", which emask cannot use");
}

bool field_ok(std::uint32_t field) noexcept { return field != V4L2_FIELD_ALTERNATE; }

}  // namespace

Expected<StreamFormat> stream_format_from_v4l2(const v4l2_format& fmt) {
    if (fmt.type == V4L2_BUF_TYPE_VIDEO_CAPTURE) {
        const v4l2_pix_format& pix = fmt.fmt.pix;
        const auto format = pixel_format_from_v4l2(pix.pixelformat);
        if (!format) return unusable_fourcc(pix.pixelformat);
        if (!field_ok(pix.field))
            return Status(StatusCode::kUnsupported, "the device delivers alternate fields, not frames");
        auto layout = contiguous_layout(*format, pix.width, pix.height, pix.bytesperline, pix.sizeimage);
        if (!layout) return layout.status();
        layout->device_fourcc = pix.pixelformat;
        return layout;
    }
    if (fmt.type != V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE)
        return Status(StatusCode::kProtocol, "unexpected v4l2_format type " + std::to_string(fmt.type));
    const v4l2_pix_format_mplane& mp = fmt.fmt.pix_mp;
    const auto format = pixel_format_from_v4l2(mp.pixelformat);
    if (!format) return unusable_fourcc(mp.pixelformat);
    if (!field_ok(mp.field))
        return Status(StatusCode::kUnsupported, "the device delivers alternate fields, not frames");
    if (mp.num_planes == 0 || mp.num_planes > 3)
        return Status(StatusCode::kProtocol,
                      "the device reported " + std::to_string(mp.num_planes) + " planes");
    if (mp.num_planes == 1) {
        auto layout = contiguous_layout(*format, mp.width, mp.height, mp.plane_fmt[0].bytesperline,
                                        mp.plane_fmt[0].sizeimage);
        if (!layout) return layout.status();
        layout->device_fourcc = mp.pixelformat;
        return layout;
    }
    // One memory plane per colour plane (NV12M, YUV420M).
    if (mp.num_planes != plane_count(*format))
        return Status(StatusCode::kProtocol, fourcc_to_string(mp.pixelformat) + " with " +
                                                 std::to_string(mp.num_planes) + " memory planes");
    if (mp.width == 0 || mp.height == 0)
        return Status(StatusCode::kProtocol, "the device reported a zero size");
    StreamFormat f;
    f.format = *format;
    f.width_px = mp.width;
    f.height_px = mp.height;
    f.plane_count = mp.num_planes;
    f.device_fourcc = mp.pixelformat;
    for (std::uint32_t i = 0; i < mp.num_planes; ++i) {
        const bool chroma = i > 0;
        const std::uint32_t rows = chroma ? (mp.height + 1U) / 2U : mp.height;
        std::uint32_t need = min_stride_bytes(*format, mp.width);
        if (chroma && *format == PixelFormat::kYuv420) need = (mp.width + 1U) / 2U;
        const std::uint32_t stride = mp.plane_fmt[i].bytesperline;
        if (stride < need)
            return Status(StatusCode::kProtocol, "plane " + std::to_string(i) + " bytesperline " +
                                                     std::to_string(stride) + " < " + std::to_string(need));
        const std::uint64_t size = static_cast<std::uint64_t>(stride) * rows;
        if (size > mp.plane_fmt[i].sizeimage)
            return Status(StatusCode::kProtocol, "plane " + std::to_string(i) + " sizeimage " +
                                                     std::to_string(mp.plane_fmt[i].sizeimage) + " < " +
                                                     std::to_string(size));
        f.planes[i] = {i, 0, stride, static_cast<std::uint32_t>(size)};
    }
    return f;
}

V4l2Timestamp classify_v4l2_timestamp(std::uint32_t buffer_flags) noexcept {
    V4l2Timestamp t;
    t.monotonic = (buffer_flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
    t.source = (buffer_flags & V4L2_BUF_FLAG_TSTAMP_SRC_MASK) == V4L2_BUF_FLAG_TSTAMP_SRC_SOE
                   ? TimestampSource::kStartOfExposure
                   : TimestampSource::kEndOfFrame;
    return t;
}

std::int64_t exposure_us_to_v4l2(std::uint32_t exposure_us) noexcept {
    return (static_cast<std::int64_t>(exposure_us) + kV4l2ExposureUnitUs / 2) / kV4l2ExposureUnitUs;
}

std::uint32_t v4l2_to_exposure_us(std::int64_t units) noexcept {
    if (units <= 0) return 0;
    const std::int64_t us = units * kV4l2ExposureUnitUs;
    return us > std::numeric_limits<std::uint32_t>::max() ? std::numeric_limits<std::uint32_t>::max()
                                                          : static_cast<std::uint32_t>(us);
}

std::int64_t clamp_to_control(std::int64_t value, std::int64_t min, std::int64_t max,
                              std::int64_t step) noexcept {
    if (max < min) return min;
    std::int64_t v = std::clamp(value, min, max);
    if (step > 1) {
        const std::int64_t k = (v - min + step / 2) / step;
        v = min + k * step;
        while (v > max) v -= step;
    }
    return v;
}

std::uint32_t fraction_to_us(std::uint32_t numerator, std::uint32_t denominator) noexcept {
    if (denominator == 0) return 0;
    const std::uint64_t us =
        (static_cast<std::uint64_t>(numerator) * 1'000'000U + denominator / 2U) / denominator;
    return us > std::numeric_limits<std::uint32_t>::max() ? std::numeric_limits<std::uint32_t>::max()
                                                          : static_cast<std::uint32_t>(us);
}

TimePerFrame time_per_frame_for_us(std::uint32_t us) noexcept {
    if (us == 0) return {0, 1};
    const auto n = static_cast<std::uint32_t>((1'000'000U + us / 2U) / us);  // frames per second, rounded
    if (n >= 1 && fraction_to_us(1, n) == us) return {1, n};
    const auto ntsc = static_cast<std::uint32_t>((1'001'000ULL + us / 2U) / us);  // 1000 x fps x 1.001
    if (ntsc >= 1 && ntsc <= 4'000'000U && fraction_to_us(1001, 1000 * ntsc) == us)
        return {1001, 1000 * ntsc};
    return {us, 1'000'000};
}

std::uint32_t choose_frame_duration_us(std::uint32_t wanted_us, const FrameIntervals& intervals) noexcept {
    if (intervals.discrete) {
        std::uint32_t best = wanted_us;
        std::uint64_t best_err = std::numeric_limits<std::uint64_t>::max();
        for (std::uint32_t d : intervals.durations_us) {
            const std::uint64_t err = d > wanted_us ? d - wanted_us : wanted_us - d;
            if (err < best_err) {
                best_err = err;
                best = d;
            }
        }
        return best;
    }
    return static_cast<std::uint32_t>(
        clamp_to_control(wanted_us, intervals.min_us, intervals.max_us, intervals.step_us));
}

RectPx clamp_rect(const RectPx& roi, const RectPx& bounds) noexcept {
    RectPx r = roi;
    r.width_px = std::min(r.width_px, bounds.width_px);
    r.height_px = std::min(r.height_px, bounds.height_px);
    const std::int64_t max_x = static_cast<std::int64_t>(bounds.x_px) + bounds.width_px - r.width_px;
    const std::int64_t max_y = static_cast<std::int64_t>(bounds.y_px) + bounds.height_px - r.height_px;
    r.x_px = static_cast<std::int32_t>(std::clamp<std::int64_t>(r.x_px, bounds.x_px, max_x));
    r.y_px = static_cast<std::int32_t>(std::clamp<std::int64_t>(r.y_px, bounds.y_px, max_y));
    return r;
}

}  // namespace emask::drivers::camera_internal
