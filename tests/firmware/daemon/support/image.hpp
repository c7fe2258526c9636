// 8-bit images decoded from the PNG bytes a test fetched from the appliance
// (OpenCV imgcodecs: tests run on the host side only).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "emask/drivers/status.hpp"

namespace emask::firmware::daemon::testing {

struct Image8 {
    std::uint32_t width = 0;
    std::uint32_t height = 0;
    std::uint32_t channels = 0;      // 1 (gray) or 3 (R, G, B in that order)
    std::vector<std::uint8_t> data;  // height x width x channels, no padding

    const std::uint8_t* at(std::uint32_t x, std::uint32_t y) const noexcept {
        return &data[(static_cast<std::size_t>(y) * width + x) * channels];
    }
    double luma(std::uint32_t x, std::uint32_t y) const noexcept;
};

// Decodes an 8-bit gray or colour PNG (alpha dropped, BGR turned to RGB).
// Errors: kProtocol for bytes that are not such a PNG (16-bit included).
drivers::Expected<Image8> decode_png8(std::span<const std::uint8_t> png);

// Encodes (for tests of the helpers). Errors: kInvalidArgument for a bad size.
drivers::Expected<std::vector<std::uint8_t>> encode_png8(const Image8& image);

}  // namespace emask::firmware::daemon::testing
