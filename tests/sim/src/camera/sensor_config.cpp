#include "sensor_config.hpp"

#include <algorithm>
#include <cstdio>

namespace emask::sim::camera_internal {
namespace {

namespace ps = emask::protocol::sim;

void note(std::string& notes, const std::string& line) {
    if (!notes.empty()) notes += '\n';
    notes += line;
}

std::uint32_t clamp_step(std::uint32_t v, std::uint32_t lo, std::uint32_t hi, std::uint32_t step) noexcept {
    v = std::clamp(v, lo, hi);
    if (step > 1) v = lo + (v - lo) / step * step;
    return v;
}

std::string milli_text(std::uint32_t milli) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3f", milli / 1000.0);
    return buf;
}

}  // namespace

ps::CameraInfo sensor_info(const SimSensorModel& s) {
    ps::CameraInfo i;
    i.name = s.name;
    i.max_width_px = s.max_width_px;
    i.max_height_px = s.max_height_px;
    i.min_width_px = s.min_width_px;
    i.min_height_px = s.min_height_px;
    i.width_step_px = s.width_step_px;
    i.height_step_px = s.height_step_px;
    i.format_mask = ps::kFormatBitMono8 | ps::kFormatBitRgb888;
    i.min_exposure_us = s.min_exposure_us;
    i.max_exposure_us = s.max_frame_duration_us;
    i.min_gain_milli = s.min_gain_milli;
    i.max_gain_milli = s.max_gain_milli;
    i.min_frame_duration_us = readout_us(s, s.max_height_px) + s.frame_blanking_us;
    i.max_frame_duration_us = s.max_frame_duration_us;
    i.line_time_ns = s.line_time_ns;
    i.max_buffers = s.max_buffers;
    return i;
}

std::uint32_t readout_us(const SimSensorModel& s, std::uint32_t height_px) noexcept {
    const std::uint64_t ns = static_cast<std::uint64_t>(height_px) * s.line_time_ns;
    return static_cast<std::uint32_t>((ns + 999U) / 1000U);
}

std::uint32_t bytes_per_pixel(ps::SimPixelFormat format) noexcept {
    return format == ps::SimPixelFormat::kRgb888 ? 3U : 1U;
}

std::uint32_t default_exposure_us(const SimSensorModel& s, std::uint32_t frame_duration_us) noexcept {
    return std::clamp(s.default_exposure_us, s.min_exposure_us, frame_duration_us);
}

ps::CameraExposureReply clamp_exposure(const SimSensorModel& s, std::uint32_t frame_duration_us,
                                       std::uint32_t exposure_us, std::uint32_t gain_milli) noexcept {
    // A global-shutter sensor cannot integrate longer than one frame period.
    return ps::CameraExposureReply{std::clamp(exposure_us, s.min_exposure_us, frame_duration_us),
                                   std::clamp(gain_milli, s.min_gain_milli, s.max_gain_milli)};
}

ps::CameraConfigReply validate_config(const SimSensorModel& s, const ps::CameraConfigBody& asked) {
    ps::CameraConfigReply r;
    ps::CameraConfigBody c = asked;
    if (c.width_px == 0) c.width_px = s.max_width_px;
    if (c.height_px == 0) c.height_px = s.max_height_px;
    const std::uint32_t w = clamp_step(c.width_px, s.min_width_px, s.max_width_px, s.width_step_px);
    if (w != c.width_px)
        note(r.notes, "width_px: the sensor offers " + std::to_string(s.min_width_px) + ".." +
                          std::to_string(s.max_width_px) + " in steps of " + std::to_string(s.width_step_px) +
                          " (a centred crop)");
    c.width_px = w;
    const std::uint32_t h = clamp_step(c.height_px, s.min_height_px, s.max_height_px, s.height_step_px);
    if (h != c.height_px)
        note(r.notes, "height_px: the sensor offers " + std::to_string(s.min_height_px) + ".." +
                          std::to_string(s.max_height_px) + " in steps of " +
                          std::to_string(s.height_step_px) + " (a centred crop)");
    c.height_px = h;

    r.readout_us = readout_us(s, c.height_px);
    const std::uint32_t min_fd = r.readout_us + s.frame_blanking_us;
    if (c.frame_duration_us == 0) c.frame_duration_us = std::max(s.default_frame_duration_us, min_fd);
    const std::uint32_t fd = std::clamp(c.frame_duration_us, min_fd, s.max_frame_duration_us);
    if (fd != c.frame_duration_us)
        note(r.notes, "frame_duration_us: " + std::to_string(min_fd) + ".." +
                          std::to_string(s.max_frame_duration_us) + " at " + std::to_string(c.height_px) +
                          " rows (readout " + std::to_string(r.readout_us) + " us + blanking " +
                          std::to_string(s.frame_blanking_us) + " us)");
    c.frame_duration_us = fd;

    if (c.has_exposure) {
        const auto e = clamp_exposure(s, fd, c.exposure_us, s.min_gain_milli);
        if (e.exposure_us != c.exposure_us)
            note(r.notes, "exposure_us: " + std::to_string(s.min_exposure_us) + ".." + std::to_string(fd) +
                              " (at most one frame duration)");
        c.exposure_us = e.exposure_us;
    }
    if (c.has_gain) {
        const std::uint32_t g = std::clamp(c.gain_milli, s.min_gain_milli, s.max_gain_milli);
        if (g != c.gain_milli)
            note(r.notes,
                 "analogue_gain: " + milli_text(s.min_gain_milli) + ".." + milli_text(s.max_gain_milli));
        c.gain_milli = g;
    }
    const std::uint32_t n = std::clamp(c.buffer_count, s.min_buffers, s.max_buffers);
    if (n != c.buffer_count)
        note(r.notes,
             "buffer_count: " + std::to_string(s.min_buffers) + ".." + std::to_string(s.max_buffers));
    c.buffer_count = n;

    const std::uint32_t row = c.width_px * bytes_per_pixel(c.format);
    const std::uint32_t align = std::max<std::uint32_t>(1, s.stride_align_bytes);
    r.stride_bytes = (row + align - 1) / align * align;
    r.buffer_size_bytes = r.stride_bytes * c.height_px;
    r.config = c;
    r.adjusted = !(c == asked);
    return r;
}

std::string check_sensor_model(const SimSensorModel& s) {
    if (s.min_width_px == 0 || s.min_width_px > s.max_width_px) return "sensor width range";
    if (s.min_height_px == 0 || s.min_height_px > s.max_height_px) return "sensor height range";
    if (s.min_exposure_us == 0) return "sensor min_exposure_us";
    if (s.min_gain_milli == 0 || s.min_gain_milli > s.max_gain_milli) return "sensor gain range";
    if (s.min_buffers < 1 || s.min_buffers > s.max_buffers || s.max_buffers > ps::kCameraMaxBuffers)
        return "sensor buffer range (1.." + std::to_string(ps::kCameraMaxBuffers) + ")";
    if (readout_us(s, s.max_height_px) + s.frame_blanking_us > s.max_frame_duration_us)
        return "sensor max_frame_duration_us (shorter than a full-size readout)";
    return {};
}

}  // namespace emask::sim::camera_internal
