// The assembler against the simulated world's truth: the scan scene rendered
// through a narrow crop around the axis at rippled angles, assembled, and
// compared with the subject's cylindrical texture (docs/simulation.md: the
// slit at turntable angle a sees subject angle θ = −a, so panorama column k
// is truth column (N − k) mod N).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "emask/firmware/slitscan.hpp"
#include "emask/sim/render.hpp"

namespace emask::firmware {
namespace {

constexpr std::uint32_t kTruthRows = 256;

sim::CameraModel crop_camera() {
    sim::CameraModel c;
    c.width_px = 40;
    c.height_px = 360;
    c.focal_px = 900.0;
    c.cx_px = 19.5;  // the axis projects to the crop's centre, between two pixel columns
    c.cy_px = 179.5;
    c.distance_mm = 1000.0;
    return c;
}

struct Scan {
    std::uint32_t columns = 0;
    std::vector<std::uint8_t> pixels;  // rows × columns × 3
    std::vector<std::uint8_t> mask;
    SlitScanStats stats;
};

// Renders and assembles one scan; direction +1 or −1.
Scan scan(int direction, std::uint32_t columns) {
    const sim::CameraModel cam = crop_camera();
    auto renderer = sim::make_renderer(cam, {EMASK_SIM_DATA_DIR, ""});
    EXPECT_TRUE(renderer) << renderer.status().message();
    if (!renderer) return {};
    PanoramaGeometry g;
    g.columns_per_turn = columns;
    g.width_px = cam.width_px;
    g.rows = cam.height_px;
    g.format = SlitPixelFormat::kRgb888;
    g.slit_x_px = cam.cx_px;
    g.margin_deg = 10;
    SlitScanAssembler assembler(g);
    EXPECT_TRUE(assembler.ok()) << check_geometry(g);
    const std::size_t stride = std::size_t{cam.width_px} * 3;
    std::vector<std::uint8_t> frame(stride * cam.height_px);
    const double column_deg = 360.0 / columns;
    double angle_deg = 3.3 * direction;
    for (std::uint64_t i = 0; std::abs(angle_deg) < 376.0; ++i) {
        sim::RenderInput in;
        in.scene = sim::SceneKind::kScan;
        in.format = sim::RenderFormat::kRgb888;
        in.exposure_us = 4000;
        in.photo_light = 1.0;
        in.turntable_angle_rad = angle_deg * std::numbers::pi / 180.0;
        in.noise_seed = 1000 + i;
        (*renderer)->render(in, frame.data(), stride, nullptr);
        const SlitFrameView view{frame.data(), cam.width_px, cam.height_px, stride, SlitPixelFormat::kRgb888};
        EXPECT_EQ(assembler.add_slit(view, angle_deg), SlitScanError::kNone);
        // 0.6 .. 1.4 columns per frame: a speed ripple, so frames are not on the grid.
        angle_deg += direction * column_deg * (1.0 + 0.4 * std::sin(0.37 * static_cast<double>(i)));
    }
    const PanoramaResult r = assembler.finish();
    return {columns, std::vector<std::uint8_t>(r.pixels.begin(), r.pixels.end()),
            std::vector<std::uint8_t>(r.column_mask.begin(), r.column_mask.end()), r.stats};
}

double luma(const std::uint8_t* rgb) { return 0.299 * rgb[0] + 0.587 * rgb[1] + 0.114 * rgb[2]; }

struct Match {
    std::vector<double> truth;  // albedo luma
    std::vector<double> pano;   // panorama luma at the truth sample's image row
    std::vector<double> truth_rgb;
    std::vector<double> pano_rgb;
};

// Pairs every truth texel that has a surface with the panorama sample that
// shows it: truth column c ↔ panorama column (N − c + shift) mod N; height
// Y at radius R ↔ image row v = cy − f·Y/(D − R) (where the slit's ray meets
// that surface point). `mirror = false` pairs column c with column c instead
// (the wrong convention), as a control.
Match match(const Scan& s, const sim::CylindricalTruth& t, int shift, bool mirror = true) {
    const sim::CameraModel cam = crop_camera();
    const std::uint32_t columns = s.columns;
    Match m;
    for (std::uint32_t c = 0; c < t.columns; ++c) {
        const std::uint32_t k =
            (mirror ? (columns - c + columns + static_cast<std::uint32_t>(shift + 64) - 64) : c) % columns;
        if (s.mask[k] == 0) continue;
        for (std::uint32_t row = 0; row < t.rows; ++row) {
            const double radius = t.radius_mm[std::size_t{row} * t.columns + c];
            if (radius <= 0) continue;
            const double y_mm = t.y_top_mm - row * t.y_step_mm;
            const double v = cam.cy_px - cam.focal_px * y_mm / (cam.distance_mm - radius);
            if (v < 0 || v > cam.height_px - 2.0) continue;
            const auto v0 = static_cast<std::size_t>(v);
            const double f = v - static_cast<double>(v0);
            const std::uint8_t* a = &s.pixels[(v0 * columns + k) * 3];
            const std::uint8_t* b = &s.pixels[((v0 + 1) * columns + k) * 3];
            const std::uint8_t* truth = &t.rgb[(std::size_t{row} * t.columns + c) * 3];
            m.truth.push_back(luma(truth));
            m.pano.push_back((1 - f) * luma(a) + f * luma(b));
            for (int ch = 0; ch < 3; ++ch) {
                m.truth_rgb.push_back(truth[ch]);
                m.pano_rgb.push_back((1 - f) * a[ch] + f * b[ch]);
            }
        }
    }
    return m;
}

double ncc(const std::vector<double>& x, const std::vector<double>& y) {
    const auto n = static_cast<double>(x.size());
    double mx = 0, my = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
        mx += x[i];
        my += y[i];
    }
    mx /= n;
    my /= n;
    double sxy = 0, sxx = 0, syy = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
        sxy += (x[i] - mx) * (y[i] - my);
        sxx += (x[i] - mx) * (x[i] - mx);
        syy += (y[i] - my) * (y[i] - my);
    }
    return sxy / std::sqrt(sxx * syy);
}

// PSNR of the panorama against the albedo after one least-squares gain (the
// renderer's exposure × shading scale is not part of the texture).
double psnr_after_gain(const Match& m) {
    double st = 0, sp = 0;
    for (std::size_t i = 0; i < m.truth_rgb.size(); ++i) {
        st += m.truth_rgb[i] * m.truth_rgb[i];
        sp += m.truth_rgb[i] * m.pano_rgb[i];
    }
    const double gain = sp / st;
    double se = 0;
    for (std::size_t i = 0; i < m.truth_rgb.size(); ++i) {
        const double e = m.pano_rgb[i] - gain * m.truth_rgb[i];
        se += e * e;
    }
    return 10.0 * std::log10(255.0 * 255.0 / (se / static_cast<double>(m.truth_rgb.size())));
}

void expect_registered(const Scan& s, const sim::CylindricalTruth& truth, const char* label) {
    ASSERT_EQ(s.pixels.size(), std::size_t{s.columns} * crop_camera().height_px * 3);
    ASSERT_EQ(truth.columns, s.columns);
    EXPECT_EQ(s.stats.columns_void, 0U) << label;
    EXPECT_EQ(s.stats.gaps_not_bridged, 0U) << label;
    // The 10° margin: floor(10° / column) + 1 columns are met twice.
    const auto margin_columns = static_cast<std::uint32_t>(10.0 * s.columns / 360.0) + 1;
    EXPECT_EQ(s.stats.columns_blended, margin_columns) << label;
    // Normalised cross-correlation against the truth at column shifts −6..6.
    double best = -2;
    int best_shift = 99;
    std::vector<double> score(13);
    for (int d = -6; d <= 6; ++d) {
        const Match m = match(s, truth, d);
        score[static_cast<std::size_t>(d + 6)] = ncc(m.truth, m.pano);
        if (score[static_cast<std::size_t>(d + 6)] > best) {
            best = score[static_cast<std::size_t>(d + 6)];
            best_shift = d;
        }
    }
    // Sub-column peak by a parabola through the best and its neighbours.
    double sub = best_shift;
    if (best_shift > -6 && best_shift < 6) {
        const double l = score[static_cast<std::size_t>(best_shift + 5)];
        const double c = score[static_cast<std::size_t>(best_shift + 6)];
        const double r = score[static_cast<std::size_t>(best_shift + 7)];
        sub = best_shift + 0.5 * (l - r) / (l - 2 * c + r);
    }
    const Match at_zero = match(s, truth, 0);
    const double psnr = psnr_after_gain(at_zero);
    const double wrong = ncc(match(s, truth, 0, false).truth, match(s, truth, 0, false).pano);
    std::printf(
        "[%s] misregistration %+.2f columns (best shift %d), NCC %.3f, unmirrored NCC %.3f, "
        "PSNR after gain %.1f dB over %zu texels, frames %llu, max step %.3f deg\n",
        label, sub, best_shift, best, wrong, psnr, at_zero.truth.size(),
        static_cast<unsigned long long>(s.stats.frames_used), s.stats.max_step_deg);
    EXPECT_GE(sub, -1.0) << label;
    EXPECT_LE(sub, 1.0) << label;
    EXPECT_GE(best, 0.80) << label;
    EXPECT_LE(best, 1.0) << label;
    EXPECT_LT(wrong, best - 0.1) << label;  // the convention matters: the mirror is what matches
    EXPECT_GE(psnr, 25.0) << label;
    EXPECT_LE(psnr, 60.0) << label;
}

// Debug builds render ~60 frames/s here, so the two directions are separate
// tests (ctest may run them in parallel) and the negative one is coarser.
TEST(SlitScanSimAccuracy, PositiveSpinMatchesTheCylindricalTruth) {
    auto truth = sim::cylindrical_truth({EMASK_SIM_DATA_DIR, ""}, 360, kTruthRows);
    ASSERT_TRUE(truth) << truth.status().message();
    expect_registered(scan(+1, 360), *truth, "positive, 360 columns");
}

TEST(SlitScanSimAccuracy, NegativeSpinMatchesTheCylindricalTruth) {
    auto truth = sim::cylindrical_truth({EMASK_SIM_DATA_DIR, ""}, 180, kTruthRows);
    ASSERT_TRUE(truth) << truth.status().message();
    expect_registered(scan(-1, 180), *truth, "negative, 180 columns");
}

}  // namespace
}  // namespace emask::firmware
