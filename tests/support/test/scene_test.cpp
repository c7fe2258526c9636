#include "emask/test_support/scene.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace emask::test_support {
namespace {

Scene one_spot_scene(int bits) {
    Scene s;
    s.width_px = 64;
    s.height_px = 48;
    s.row_padding_px = 5;
    s.frame_count = 6;
    s.seed = 99;
    s.sensor.bits_per_pixel = bits;
    s.sensor.saturation_dn = bits == 8 ? 255.0 : 4095.0;
    s.sensor.gain_e_per_dn = 2.0;
    s.sensor.read_noise_e = 3.0;
    s.background = {10.0, 0.05, -0.02};
    SpotSpec spot;
    spot.id = 7;
    spot.shape = GaussianSpot{1.5};
    spot.flux_dn = 3000.0;
    spot.trajectory.start = {30.25, 20.6};
    spot.trajectory.vx_px_per_frame = 0.5;
    spot.hidden = {{2, 3}};
    s.spots.push_back(spot);
    return s;
}

TEST(SupportScene, ExpectedImageHoldsTheFluxAtTheTrueCentroid) {
    const SceneRenderer r(one_spot_scene(16));
    const Scene& s = r.scene();
    const std::vector<double> e = r.expected_dn(1);
    double sum = 0.0;
    double sx = 0.0;
    double sy = 0.0;
    for (int y = 0; y < s.height_px; ++y) {
        for (int x = 0; x < s.width_px; ++x) {
            const double v = e[static_cast<std::size_t>(y * s.width_px + x)] - s.background.at(x, y);
            sum += v;
            sx += v * x;
            sy += v * y;
        }
    }
    EXPECT_NEAR(sum, 3000.0, 3000.0 * 1e-6);
    EXPECT_NEAR(sx / sum, 30.75, 1e-6);  // frame 1: start + 0.5
    EXPECT_NEAR(sy / sum, 20.6, 1e-6);
}

TEST(SupportScene, TruthFollowsTheTrajectoryAndBlinks) {
    const SceneRenderer r(one_spot_scene(8));
    for (int f = 0; f < 6; ++f) {
        const auto t = r.truth(f);
        ASSERT_EQ(t.size(), 1u);
        EXPECT_EQ(t[0].id, 7);
        EXPECT_DOUBLE_EQ(t[0].x_px, 30.25 + 0.5 * f);
        EXPECT_DOUBLE_EQ(t[0].y_px, 20.6);
        EXPECT_EQ(t[0].visible, f != 2 && f != 3);
    }
    // While hidden the spot's light is gone from the expected image.
    const auto hidden = r.expected_dn(2);
    EXPECT_NEAR(hidden[static_cast<std::size_t>(21 * 64 + 31)], r.scene().background.at(31, 21), 1e-12);
}

TEST(SupportScene, FramesAreDeterministicPerIndex) {
    const SceneRenderer a(one_spot_scene(16));
    const SceneRenderer b(one_spot_scene(16));
    const Frame f3 = a.render(3);
    EXPECT_EQ(f3.pixels16, b.render(3).pixels16);
    EXPECT_NE(f3.pixels16, a.render(4).pixels16);
    const auto all = b.render_all();
    ASSERT_EQ(all.size(), 6u);
    EXPECT_EQ(all[3].pixels16, f3.pixels16);
}

TEST(SupportScene, StrideAndPaddingAreHonoured) {
    for (const int bits : {8, 16}) {
        const SceneRenderer r(one_spot_scene(bits));
        const Frame f = r.render(0);
        const int bytes = bits / 8;
        EXPECT_EQ(f.stride_bytes, (64 + 5) * bytes);
        EXPECT_EQ(f.bits_per_pixel, bits);
        // Padding keeps the marker; the spot's pixel is bright.
        if (bits == 8) {
            EXPECT_EQ(f.pixels8[64], 0xA5);
            EXPECT_EQ(f.data8()[21 * f.stride_bytes + 30], f.at(30, 21));
        } else {
            EXPECT_EQ(f.pixels16[64], 0xA5A5);
            EXPECT_EQ(f.data16()[21 * f.stride_bytes / 2 + 30], f.at(30, 21));
        }
        EXPECT_GT(f.at(30, 21), 100u);
        EXPECT_LT(f.at(0, 47), 40u);
    }
}

TEST(SupportScene, NoiseHasThePoissonPlusReadVariance) {
    Scene s;
    s.width_px = 400;
    s.height_px = 300;
    s.sensor.bits_per_pixel = 16;
    s.sensor.saturation_dn = 4095;
    s.sensor.gain_e_per_dn = 2.0;
    s.sensor.read_noise_e = 3.0;
    s.background.level_dn = 100.0;
    const Frame f = SceneRenderer(s).render(0);
    double sum = 0.0;
    double sum2 = 0.0;
    const double n = 400.0 * 300.0;
    for (int y = 0; y < 300; ++y) {
        for (int x = 0; x < 400; ++x) {
            const double v = f.at(x, y);
            sum += v;
            sum2 += v * v;
        }
    }
    const double mean = sum / n;
    const double var = sum2 / n - mean * mean;
    const double expected_var = s.sensor.variance_dn2(100.0, true);  // 50 + 2.25 + 1/12
    EXPECT_NEAR(expected_var, 52.333, 1e-3);
    EXPECT_NEAR(mean, 100.0, 5.0 * std::sqrt(expected_var / n));
    EXPECT_NEAR(var, expected_var, 5.0 * expected_var * std::sqrt(2.0 / n));
}

TEST(SupportScene, SaturationClipsAndIsCounted) {
    Scene s = one_spot_scene(8);
    s.spots[0].flux_dn = 40000.0;  // peak ~ 2800 DN, far above 255
    const Frame f = SceneRenderer(s).render(0);
    EXPECT_GT(f.saturated_pixels, 5u);
    EXPECT_LT(f.saturated_pixels, 200u);
    EXPECT_EQ(f.at(30, 21), 255u);
}

TEST(SupportScene, HotPixelsAndGlintsAreDrawn) {
    Scene s = one_spot_scene(8);
    s.hot_pixels.push_back({5, 6, 250.0});
    Glint g;
    g.centre = {50.0, 10.0};
    g.peak_dn = 150.0;
    s.glints.push_back(g);
    const Frame f = SceneRenderer(s).render(0);
    EXPECT_EQ(f.at(5, 6), 250u);
    EXPECT_GT(f.at(50, 10), 120u);
    EXPECT_GT(f.at(56, 10), 60u);  // one major sigma along the streak
    EXPECT_LT(f.at(50, 14), 40u);  // five minor sigmas across it
}

TEST(SupportScene, InvalidScenesAreRejected) {
    Scene s = one_spot_scene(8);
    s.sensor.saturation_dn = 300.0;
    EXPECT_THROW(SceneRenderer{s}, std::invalid_argument);
    s = one_spot_scene(8);
    s.spots.push_back(s.spots[0]);
    EXPECT_THROW(SceneRenderer{s}, std::invalid_argument);
    s = one_spot_scene(8);
    s.sensor.bits_per_pixel = 12;
    EXPECT_THROW(SceneRenderer{s}, std::invalid_argument);
    s = one_spot_scene(8);
    s.spots[0].shape = GaussianSpot{-1.0};
    EXPECT_THROW(SceneRenderer{s}, std::invalid_argument);
}

TEST(SupportScene, GridOfSpotsFillsTheFrameInRasterOrder) {
    Random rng(5);
    const auto spots = grid_of_spots(64, 512, 384, 16, GaussianSpot{1.8}, 1000.0, 0.0, rng);
    ASSERT_EQ(spots.size(), 64u);
    for (std::size_t k = 0; k < spots.size(); ++k) {
        EXPECT_EQ(spots[k].id, k);
        const PointPx p = spots[k].trajectory.start;
        EXPECT_GE(p.x_px, 16.0);
        EXPECT_LT(p.x_px, 512.0 - 16.0);
        EXPECT_GE(p.y_px, 16.0);
        EXPECT_LT(p.y_px, 384.0 - 16.0);
        if (k > 0) {
            const PointPx q = spots[k - 1].trajectory.start;
            EXPECT_TRUE(p.y_px > q.y_px + 10.0 ||
                        (std::fabs(p.y_px - q.y_px) < 1.0 && p.x_px > q.x_px + 10.0));
        }
    }
}

TEST(SupportScene, FluxForPeak) {
    const SpotShape shape = GaussianSpot{1.8};
    const double flux = flux_for_peak(shape, 1000.0);
    PixelPatch p;
    SpotModel(shape).integrate(3.0, 3.0, p);
    EXPECT_NEAR(flux * p.at(3, 3), 1000.0, 1e-9);
}

}  // namespace
}  // namespace emask::test_support
