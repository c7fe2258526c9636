// A small PNG writer for device-side tools (emask-hw camera capture, the
// firmware's panoramas): libpng, no OpenCV. Rows may be padded (stride).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "emask/drivers/status.hpp"

namespace emask::drivers {

enum class PngPixel : std::uint8_t {
    kGray8,   // 1 byte per pixel
    kGray16,  // 2 bytes per pixel, host (little-endian) order in memory
    kRgb8,    // 3 bytes per pixel: R, G, B
};

struct PngImage {
    const std::uint8_t* data = nullptr;  // first row
    std::uint32_t width_px = 0;
    std::uint32_t height_px = 0;
    std::uint32_t stride_bytes = 0;  // from one row to the next, >= width * bytes per pixel
    PngPixel pixel = PngPixel::kGray8;
};

// Writes `image` to `path` (replacing it). On failure nothing partial is
// left behind. Errors, each naming the file: kInvalidArgument (no data, zero
// size, stride below the row size), kNotFound/kPermission/kIo (cannot create
// or write the file), kIo (libpng's own message).
Status write_png(const std::string& path, const PngImage& image);

// Encodes `image` to PNG bytes in memory (for writers that store the bytes
// themselves, e.g. the firmware's session store). Errors: kInvalidArgument
// (as write_png, messages start "png:"), kIo (libpng's own message).
Expected<std::vector<std::uint8_t>> encode_png(const PngImage& image);

}  // namespace emask::drivers
