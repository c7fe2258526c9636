#include "camera/config_diff.hpp"

#include <cstdio>
#include <optional>

namespace emask::drivers::camera_internal {
namespace {

std::string text(std::uint32_t v) { return std::to_string(v); }

std::string text(float v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", static_cast<double>(v));
    return buf;
}

std::string text(const RectPx& r) { return to_string(r); }

template <typename T>
std::string text(const std::optional<T>& v) {
    return v ? text(*v) : std::string("(device default)");
}

template <typename T>
void compare(std::vector<std::string>& out, const char* name, const T& asked, const T& got) {
    if (!(asked == got)) out.push_back(std::string(name) + " " + text(asked) + " -> " + text(got));
}

}  // namespace

std::string to_string(const RectPx& rect) {
    return std::to_string(rect.x_px) + "," + std::to_string(rect.y_px) + "/" + std::to_string(rect.width_px) +
           "x" + std::to_string(rect.height_px);
}

std::vector<std::string> describe_adjustments(const CameraConfig& asked, const CameraConfig& got) {
    std::vector<std::string> out;
    compare(out, "width_px", asked.width_px, got.width_px);
    compare(out, "height_px", asked.height_px, got.height_px);
    if (asked.format != got.format)
        out.push_back(std::string("format ") + emask::drivers::to_string(asked.format) + " -> " +
                      emask::drivers::to_string(got.format));
    compare(out, "frame_duration_us", asked.frame_duration_us, got.frame_duration_us);
    compare(out, "exposure_us", asked.exposure_us, got.exposure_us);
    compare(out, "analogue_gain", asked.analogue_gain, got.analogue_gain);
    compare(out, "roi", asked.roi, got.roi);
    compare(out, "buffer_count", asked.buffer_count, got.buffer_count);
    compare(out, "readout_us", asked.readout_us, got.readout_us);
    return out;
}

}  // namespace emask::drivers::camera_internal
