#include "test_renderer.hpp"

#include <cmath>
#include <cstring>

namespace emask::sim::testing {

void TestRenderer::render(const RenderInput& input, std::uint8_t* pixels, std::size_t stride_bytes,
                          FrameTruth* truth) {
    const CameraModel& cam = camera();
    const std::uint32_t row_bytes = cam.width_px * (input.format == RenderFormat::kRgb888 ? 3U : 1U);
    for (std::uint32_t y = 1; y < cam.height_px; ++y) {
        std::uint8_t* row = pixels + y * stride_bytes;
        const auto base = static_cast<std::uint8_t>(y + input.mid_exposure_us);
        for (std::uint32_t b = 0; b < row_bytes; ++b) row[b] = static_cast<std::uint8_t>(base + b);
    }
    std::memset(pixels, 0, row_bytes);
    std::uint64_t angle_bits = 0;
    std::memcpy(&angle_bits, &input.turntable_angle_rad, sizeof angle_bits);
    const auto gain_milli = static_cast<std::uint32_t>(std::lround(input.analogue_gain * 1000.0F));
    for (int i = 0; i < 8; ++i) {
        pixels[i] = static_cast<std::uint8_t>(input.mid_exposure_us >> (8 * i));
        pixels[8 + i] = static_cast<std::uint8_t>(angle_bits >> (8 * i));
    }
    for (int i = 0; i < 4; ++i) {
        pixels[16 + i] = static_cast<std::uint8_t>(input.exposure_us >> (8 * i));
        pixels[20 + i] = static_cast<std::uint8_t>(gain_milli >> (8 * i));
    }
    pixels[24] = input.scene == SceneKind::kTracking ? 1 : 0;
    if (truth == nullptr) return;
    truth->dots.clear();
    for (std::uint32_t id = 0; id < 3; ++id) {
        DotTruth d;
        d.id = id;
        d.x_px = cam.cx_px + 50.0 * std::cos(input.turntable_angle_rad + id);
        d.y_px = cam.cy_px + 20.0 * id;
        d.visible = id != 2;
        d.peak = d.visible ? 200.0 : 0.0;
        truth->dots.push_back(d);
    }
}

drivers::Expected<std::unique_ptr<Renderer>> make_test_renderer(const CameraModel& camera) {
    return std::unique_ptr<Renderer>(std::make_unique<TestRenderer>(camera));
}

DecodedPixels decode_pixels(const std::uint8_t* row0) {
    DecodedPixels d;
    std::uint64_t angle_bits = 0;
    for (int i = 0; i < 8; ++i) {
        d.mid_exposure_us |= static_cast<std::uint64_t>(row0[i]) << (8 * i);
        angle_bits |= static_cast<std::uint64_t>(row0[8 + i]) << (8 * i);
    }
    std::memcpy(&d.angle_rad, &angle_bits, sizeof angle_bits);
    for (int i = 0; i < 4; ++i) {
        d.exposure_us |= static_cast<std::uint32_t>(row0[16 + i]) << (8 * i);
        d.gain_milli |= static_cast<std::uint32_t>(row0[20 + i]) << (8 * i);
    }
    d.scene = row0[24];
    return d;
}

bool pattern_matches(const std::uint8_t* pixels, std::size_t stride_bytes, std::uint32_t row_bytes,
                     std::uint32_t height_px, std::uint64_t mid_exposure_us) {
    for (std::uint32_t y = 1; y < height_px; ++y) {
        const std::uint8_t* row = pixels + y * stride_bytes;
        const auto base = static_cast<std::uint8_t>(y + mid_exposure_us);
        for (std::uint32_t b = 0; b < row_bytes; ++b)
            if (row[b] != static_cast<std::uint8_t>(base + b)) return false;
    }
    return true;
}

}  // namespace emask::sim::testing
