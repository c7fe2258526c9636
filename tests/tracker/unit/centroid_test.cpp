// The windowed, iterated, Gaussian-weighted first moment on frames with known truth.
#include <gtest/gtest.h>

#include <cmath>

#include "centroid.hpp"
#include "column_kernel.hpp"
#include "phase_correction.hpp"
#include "synthetic.hpp"

namespace emask::tracker::unit {
namespace {

using detail::CentroidParams;
using detail::CentroidResult;
using detail::measure_centroid;

CentroidParams adaptive() {
    CentroidParams p;
    p.weight_sigma_px = 2.0;
    p.weight_factor = 1.25;
    p.max_iterations = 30;
    return p;
}

TEST(Centroid, NoiseFreeSpotIsFoundToAThousandthOfAPixelAtEveryPhase) {
    for (double fx : {0.0, 0.13, 0.25, 0.37, 0.5, 0.71}) {
        for (double fy : {0.0, 0.29, 0.5}) {
            const SpotSpec s{30 + fx, 31 + fy, 1.8, 20000};
            const auto img = render<std::uint16_t>(64, 64, {s}, {100, 0, 0, 0, 1});
            const CentroidResult c = measure_centroid(img.view(), s.x_px + 0.8, s.y_px - 0.6, adaptive());
            ASSERT_TRUE(c.ok);
            EXPECT_TRUE(c.converged);
            EXPECT_NEAR(c.x_px, s.x_px, 1e-3) << fx << "," << fy;
            EXPECT_NEAR(c.y_px, s.y_px, 1e-3) << fx << "," << fy;
            // Width of the pixel-integrated spot: sqrt(1.8^2 + 1/12).
            EXPECT_NEAR(c.sigma_px, std::sqrt(1.8 * 1.8 + 1.0 / 12), 0.02);
            EXPECT_GT(c.roundness, 0.98);
            EXPECT_LE(c.roundness, 1.0);
        }
    }
}

TEST(Centroid, ConvergesInAFewPassesFromAPredictionHalfAPixelOff) {
    const SpotSpec s{40.3, 20.8, 1.5, 5000};
    const auto img = render<std::uint16_t>(80, 48, {s}, {50, 0, 0, 0, 1});
    CentroidParams p = adaptive();
    p.adapt_weight = false;
    p.weight_sigma_px = 1.25 * std::sqrt(1.5 * 1.5 + 1.0 / 12);
    const CentroidResult c = measure_centroid(img.view(), s.x_px + 0.5, s.y_px - 0.4, p);
    ASSERT_TRUE(c.ok);
    EXPECT_TRUE(c.converged);
    EXPECT_GE(c.iterations, 2);
    EXPECT_LE(c.iterations, 4);  // Newton-scaled steps; a plain first moment needs ~10
    EXPECT_NEAR(c.x_px, s.x_px, 2e-3);
    EXPECT_NEAR(c.y_px, s.y_px, 2e-3);
}

TEST(Centroid, BackgroundGradientIsSubtracted) {
    const SpotSpec s{32.4, 32.6, 1.8, 1000};
    // A steep ramp: 3 DN/px in x, -2 DN/px in y, around a 200 DN level.
    const auto img = render<std::uint16_t>(64, 64, {s}, {300, 3.0, -2.0, 0, 1});
    const CentroidResult c = measure_centroid(img.view(), 32, 33, adaptive());
    ASSERT_TRUE(c.ok);
    EXPECT_NEAR(c.background.gx, 3.0, 0.05);
    EXPECT_NEAR(c.background.gy, -2.0, 0.05);
    EXPECT_NEAR(c.x_px, s.x_px, 3e-3);
    EXPECT_NEAR(c.y_px, s.y_px, 3e-3);
    // The integrated intensity is the spot's flux inside the window.
    const double flux = s.peak_dn * 2 * 3.141592653589793 * s.sigma_px * s.sigma_px;
    EXPECT_GT(c.intensity, 0.97 * flux);
    EXPECT_LT(c.intensity, 1.01 * flux);
}

TEST(Centroid, SpotAtTheBorderIsMeasuredWithAClippedWindow) {
    // Part of the spot is outside the frame; the truncation is modelled.
    for (double x : {0.3, 1.2, 2.4}) {
        const SpotSpec s{x, 20.5, 1.5, 3000};
        const auto img = render<std::uint16_t>(40, 40, {s}, {5, 0, 0, 0, 1});
        CentroidParams p = adaptive();
        p.adapt_weight = false;  // a tracked spot: its width is known
        p.weight_sigma_px = 1.25 * std::sqrt(1.5 * 1.5 + 1.0 / 12);
        const CentroidResult c = measure_centroid(img.view(), x + 0.5, 20.0, p);
        ASSERT_TRUE(c.ok);
        EXPECT_TRUE(c.clipped);
        EXPECT_NEAR(c.x_px, s.x_px, 0.05) << x;  // unmodelled: 0.1 to 0.9 px inwards
        EXPECT_NEAR(c.y_px, s.y_px, 0.01) << x;
    }
}

TEST(Centroid, FrameSmallerThanTheWindowIsHandled) {
    const SpotSpec s{2.0, 1.6, 0.9, 200};
    const auto img = render<std::uint8_t>(5, 4, {s}, {0, 0, 0, 0, 1});
    const CentroidResult c = measure_centroid(img.view(), 2, 2, adaptive());
    ASSERT_TRUE(c.ok);
    EXPECT_TRUE(c.clipped);
    EXPECT_NEAR(c.x_px, 2.0, 0.1);
    EXPECT_NEAR(c.y_px, 1.6, 0.1);
}

TEST(Centroid, BlackFrameEmptyFrameAndBadStartsFail) {
    const auto black = render<std::uint8_t>(32, 32, {}, {0, 0, 0, 0, 1});
    EXPECT_FALSE(measure_centroid(black.view(), 16, 16, adaptive()).ok);
    EXPECT_FALSE(measure_centroid(Gray8View{}, 16, 16, adaptive()).ok);
    const auto img = render<std::uint8_t>(32, 32, {{16, 16, 1.5, 200}});
    EXPECT_FALSE(measure_centroid(img.view(), std::nan(""), 16, adaptive()).ok);
    EXPECT_FALSE(measure_centroid(img.view(), 16, INFINITY, adaptive()).ok);
    EXPECT_FALSE(measure_centroid(img.view(), -3, 16, adaptive()).ok);
    EXPECT_FALSE(measure_centroid(img.view(), 16, 40, adaptive()).ok);
    EXPECT_TRUE(measure_centroid(img.view(), 16, 16, adaptive()).ok);
}

TEST(Centroid, FixedWindowRadiusIsHonoured) {
    const SpotSpec s{20.25, 20.75, 1.2, 3000};
    const auto img = render<std::uint16_t>(41, 41, {s}, {20, 0, 0, 0, 1});
    CentroidParams p = adaptive();
    p.fixed_radius_px = 9;
    const CentroidResult c = measure_centroid(img.view(), 20, 21, p);
    ASSERT_TRUE(c.ok);
    EXPECT_EQ(c.radius_px, 9);
    EXPECT_NEAR(c.x_px, s.x_px, 2e-3);
    EXPECT_NEAR(c.y_px, s.y_px, 2e-3);
}

TEST(Centroid, EightAndSixteenBitAgree) {
    const SpotSpec s{15.4, 16.1, 1.6, 200};
    const auto a = render<std::uint8_t>(32, 32, {s}, {10, 0, 0, 0, 1});
    const auto b = render<std::uint16_t>(32, 32, {s}, {10, 0, 0, 0, 1});
    const CentroidResult ca = measure_centroid(a.view(), 15, 16, adaptive());
    const CentroidResult cb = measure_centroid(b.view(), 15, 16, adaptive());
    ASSERT_TRUE(ca.ok && cb.ok);
    EXPECT_DOUBLE_EQ(ca.x_px, cb.x_px);
    EXPECT_DOUBLE_EQ(ca.y_px, cb.y_px);
}

TEST(Centroid, ElongatedSpotHasLowRoundness) {
    // Two overlapping spots one sigma apart along x look like one elongated blob.
    const auto img =
        render<std::uint16_t>(48, 48, {{22.5, 24, 1.5, 2000}, {25.5, 24, 1.5, 2000}}, {10, 0, 0, 0, 1});
    const CentroidResult c = measure_centroid(img.view(), 24, 24, adaptive());
    ASSERT_TRUE(c.ok);
    EXPECT_NEAR(c.x_px, 24.0, 0.01);
    EXPECT_LT(c.roundness, 0.8);
    EXPECT_GT(c.roundness, 0.3);
    EXPECT_GT(c.cxx, c.cyy);
}

TEST(Centroid, BaselineAndVectorKernelsAgree) {
    const std::vector<SpotSpec> spots = {
        {20.3, 20.7, 1.7, 900}, {44.6, 30.2, 1.2, 700}, {62.4, 10.1, 2.0, 800}};
    const auto a = render<std::uint8_t>(64, 40, spots, {12, 0.1, -0.05, 2.0, 3});
    const auto b = render<std::uint16_t>(64, 40, spots, {12, 0.1, -0.05, 2.0, 3});
    for (const SpotSpec& s : spots) {
        for (int bits : {8, 16}) {
            auto run = [&] {
                return bits == 8 ? measure_centroid(a.view(), s.x_px + 0.4, s.y_px - 0.3, adaptive())
                                 : measure_centroid(b.view(), s.x_px + 0.4, s.y_px - 0.3, adaptive());
            };
            const CentroidResult fast = run();
            const bool was = detail::force_baseline_column_kernel(true);
            EXPECT_STREQ(detail::column_kernel_name(), "baseline");
            const CentroidResult base = run();
            detail::force_baseline_column_kernel(was);
            ASSERT_TRUE(fast.ok && base.ok);
            EXPECT_NEAR(fast.x_px, base.x_px, 1e-4);
            EXPECT_NEAR(fast.y_px, base.y_px, 1e-4);
            EXPECT_NEAR(fast.intensity, base.intensity, 1e-3 * base.intensity);
            EXPECT_NEAR(fast.sigma_px, base.sigma_px, 1e-4);
        }
    }
}

TEST(PhaseCorrection, SCurveGrowsAsSpotsShrinkAndTheTableRemovesIt) {
    detail::PhaseCorrection pc;
    pc.build(1.25, 0.8);
    const double a_small = pc.amplitude_px(std::sqrt(0.35 * 0.35 + 1.0 / 12));
    const double a_mid = pc.amplitude_px(std::sqrt(0.6 * 0.6 + 1.0 / 12));
    const double a_big = pc.amplitude_px(std::sqrt(1.5 * 1.5 + 1.0 / 12));
    EXPECT_GT(a_small, 0.01);
    EXPECT_LT(a_small, 0.2);
    EXPECT_GT(a_small, a_mid);
    EXPECT_LT(a_big, 1e-3);
    // The raw estimator on tiny spots, then corrected, at many phases.
    double worst_raw = 0, worst_corrected = 0;
    for (int k = 0; k <= 16; ++k) {
        const double u = -0.5 + k / 16.0;
        double measured_sigma = 0;
        const double x = detail::PhaseCorrection::simulate_1d(0.4, u, 1.25, 0.8, &measured_sigma);
        detail::CentroidResult c;
        c.x_px = x;
        c.y_px = x;
        c.cxx = c.cyy = measured_sigma * measured_sigma;
        pc.apply(c);
        worst_raw = std::max(worst_raw, std::fabs(x - u));
        worst_corrected = std::max(worst_corrected, std::fabs(c.x_px - u));
    }
    EXPECT_GT(worst_raw, 0.01);
    EXPECT_LT(worst_corrected, 0.2 * worst_raw);  // measured: 0.081 -> 0.011 px at sigma 0.4
}

}  // namespace
}  // namespace emask::tracker::unit
