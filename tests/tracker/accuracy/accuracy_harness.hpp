// Shared pieces of the tracker accuracy tests: the reference condition, a
// runner that tracks a rendered sequence and collects errors against truth,
// and the matching Cramér–Rao bound.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "emask/test_support/crlb.hpp"
#include "emask/test_support/scene.hpp"
#include "emask/tracker/tracker.hpp"

namespace emask::tracker::accuracy {

namespace ts = emask::test_support;

// The reference condition of docs/tracker-accuracy.md: a 512 x 512 crop of
// the 1456 x 1088 global-shutter sensor, 16-bit container holding 12-bit data,
// 64 Gaussian spots (sigma 1.8 px, peak 1000 DN) moving smoothly, gain 2 e-/DN,
// read noise 3 e-, black level 16 DN, ambient 20 DN + gradient.
struct Condition {
    std::string name = "reference";
    ts::SpotShape shape = ts::GaussianSpot{1.8};
    double peak_dn = 1000.0;
    int bits_per_pixel = 16;
    double saturation_dn = 4095.0;
    double gain_e_per_dn = 2.0;
    double read_noise_e = 3.0;
    double black_level_dn = 16.0;
    ts::Background background{20.0, 0.02, 0.01};
    int width_px = 512;
    int height_px = 512;
    int row_padding_px = 8;
    int spot_count = 64;
    int frame_count = 40;
    double motion_amplitude_px = 2.5;  // Lissajous amplitude per axis
    double motion_period_frames = 23.0;
    std::uint64_t seed = 20240601;
};

Condition reference_condition();

// Scene for a condition: spots on a grid, each on its own Lissajous path with
// random phases (so the sub-pixel phase is swept uniformly).
ts::Scene make_scene(const Condition& c);

// A view on a rendered frame (8- or 16-bit as the frame is).
Gray8View view8(const ts::Frame& f);
Gray16View view16(const ts::Frame& f);
std::span<const Spot> track_frame(Tracker& t, const ts::Frame& f);
std::size_t detect_frame(Tracker& t, const ts::Frame& f);

// Seeds from truth, displaced by (dx, dy) like an operator's click.
std::vector<Seed> seeds_from_truth(std::span<const ts::SpotTruth> truth, double dx_px, double dy_px);

struct AxisStats {
    double bias_px = 0.0;
    double rms_px = 0.0;       // about the truth (includes bias)
    double crlb_rms_px = 0.0;  // sqrt of the mean per-measurement bound variance
    double ratio() const { return crlb_rms_px > 0 ? rms_px / crlb_rms_px : 0.0; }
};

struct AccuracyResult {
    AxisStats x;
    AxisStats y;
    double radial_rms_px = 0.0;
    std::size_t measurements = 0;  // (spot, frame) pairs in the statistics
    std::size_t lost = 0;          // visible spots reported lost
    std::size_t worst_spot = 0;
    double worst_error_px = 0.0;
    std::size_t saturated_pixels = 0;
};

// Renders the condition, seeds the tracker from frame 0's truth (offset by
// 0.6, -0.4 px), tracks every frame and compares frames 1.. with truth (frame 0
// is the acquisition, where the tracker learns each spot's size).
AccuracyResult measure_accuracy(const Condition& c, const TrackerConfig& config = {});

// The bound for one spot of condition c at (x, y).
ts::CrlbResult bound_at(const Condition& c, double x_px, double y_px);

// Williams' plain iterated first moment (no weighting), for comparison: a
// square window of half-size radius around the estimate, background known.
struct PlainMoment {
    double x_px = 0.0;
    double y_px = 0.0;
};
PlainMoment plain_first_moment(const ts::Frame& f, double x0_px, double y0_px, int radius_px,
                               double background_dn, int iterations = 8);

// "name=value" pairs for RecordProperty and stdout.
void report(const std::string& key, double value);
std::string fmt(double v, int precision = 4);

}  // namespace emask::tracker::accuracy
