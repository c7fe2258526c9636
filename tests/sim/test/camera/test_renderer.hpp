// A deterministic stand-in for the scene renderer: it writes what the
// camera asked for into the pixels, so a test holding a Frame can prove
// which exposure the pixels came from.
//   row 0, bytes 0..7    mid_exposure_us (u64 little-endian)
//   row 0, bytes 8..15   turntable_angle_rad (IEEE double bits, little-endian)
//   row 0, bytes 16..19  exposure_us (u32)
//   row 0, bytes 20..23  analogue gain × 1000 (u32)
//   row 0, byte 24       scene (0 scan, 1 tracking)
//   rows 1..h-1          byte b of row y = (b + y + mid_exposure_us) mod 256
// Truth: three dots on a circle of 50 px around the principal point, at
// angle + id radians, 20 px apart vertically; dot 2 is never visible.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>

#include "emask/sim/render.hpp"

namespace emask::sim::testing {

class TestRenderer final : public Renderer {
public:
    explicit TestRenderer(const CameraModel& camera) : Renderer(camera) {}
    void render(const RenderInput& input, std::uint8_t* pixels, std::size_t stride_bytes,
                FrameTruth* truth) override;
};

// The factory VirtualCameraOptions::make_renderer takes.
drivers::Expected<std::unique_ptr<Renderer>> make_test_renderer(const CameraModel& camera);

struct DecodedPixels {
    std::uint64_t mid_exposure_us = 0;
    double angle_rad = 0;
    std::uint32_t exposure_us = 0;
    std::uint32_t gain_milli = 0;
    std::uint8_t scene = 0;
};
// Reads row 0 back. Precondition: the row holds at least 25 bytes.
DecodedPixels decode_pixels(const std::uint8_t* row0);
// True when rows 1..height-1 hold the pattern for `mid_exposure_us`.
bool pattern_matches(const std::uint8_t* pixels, std::size_t stride_bytes, std::uint32_t row_bytes,
                     std::uint32_t height_px, std::uint64_t mid_exposure_us);

}  // namespace emask::sim::testing
