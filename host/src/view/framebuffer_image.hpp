// glReadPixels gives rows bottom-up in RGB; PNGs (and OpenCV) are top-down
// BGR. The conversion, and writing the screenshot.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include <opencv2/core.hpp>

namespace emask::host::view {

// rgb: width × height × 3 bytes, tightly packed, first row = bottom row of
// the picture (GL_PACK_ALIGNMENT 1). Returns a BGR8 image, top row first;
// an empty Mat when the sizes do not match.
cv::Mat framebuffer_to_bgr(std::span<const std::uint8_t> rgb, int width_px, int height_px);

// Writes a BGR8 image as PNG, creating the parent directory. Returns the
// error (one line naming the file) or nullopt.
std::optional<std::string> write_png(const std::string& path, const cv::Mat& bgr);

}  // namespace emask::host::view
