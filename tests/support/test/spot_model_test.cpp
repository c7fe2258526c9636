#include "emask/test_support/spot_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace emask::test_support {
namespace {

struct Moments {
    double sum = 0.0;
    double x = 0.0;
    double y = 0.0;
};

Moments moments(const PixelPatch& p) {
    Moments m;
    for (int y = p.y0; y < p.y0 + p.height; ++y) {
        for (int x = p.x0; x < p.x0 + p.width; ++x) {
            m.sum += p.at(x, y);
            m.x += x * p.at(x, y);
            m.y += y * p.at(x, y);
        }
    }
    m.x /= m.sum;
    m.y /= m.sum;
    return m;
}

TEST(SupportSpotModel, GaussianFluxAndCentroidAreExact) {
    // The first moment of a pixel-integrated Gaussian differs from its centre
    // only by aliasing terms ~exp(-2 pi^2 sigma^2), negligible for sigma >= 1.2.
    const SpotModel model(GaussianSpot{1.5});
    for (const double phase : {0.0, 0.13, 0.37, 0.5, 0.81}) {
        PixelPatch p;
        model.integrate(40.0 + phase, 25.0 - 0.7 * phase, p);
        const Moments m = moments(p);
        EXPECT_NEAR(m.sum, 1.0, 1e-8);
        EXPECT_NEAR(m.x, 40.0 + phase, 1e-6);
        EXPECT_NEAR(m.y, 25.0 - 0.7 * phase, 1e-6);
    }
}

TEST(SupportSpotModel, SmallGaussianShowsTheSamplingSCurve) {
    // sigma = 0.5: the pixel-grid aliasing moves the first moment off the
    // centre by an odd, periodic function of the phase (zero at 0 and 0.5).
    const SpotModel model(GaussianSpot{0.5});
    PixelPatch p;
    model.integrate(10.0, 10.0, p);
    EXPECT_NEAR(moments(p).x, 10.0, 1e-12);
    model.integrate(10.5, 10.0, p);
    EXPECT_NEAR(moments(p).x, 10.5, 1e-12);
    model.integrate(10.25, 10.0, p);
    const double bias = moments(p).x - 10.25;
    EXPECT_GT(std::fabs(bias), 1e-3);
    EXPECT_LT(std::fabs(bias), 0.1);
}

TEST(SupportSpotModel, GaussianGradientMatchesFiniteDifferences) {
    const SpotModel model(GaussianSpot{1.2});
    PixelPatch value;
    value.resize(0, 0, 15, 15);
    PixelPatch dx;
    PixelPatch dy;
    PixelPatch dw;
    model.integrate_with_gradient(7.3, 6.8, value, dx, dy, &dw);
    constexpr double h = 1e-5;
    PixelPatch a = value;
    PixelPatch b = value;
    double worst_x = 0.0;
    double worst_w = 0.0;
    auto window_values = [](const SpotModel& m, double cx, double cy, PixelPatch& out) {
        PixelPatch ddx;
        PixelPatch ddy;
        m.integrate_with_gradient(cx, cy, out, ddx, ddy, nullptr);
    };
    window_values(model, 7.3 + h, 6.8, a);
    window_values(model, 7.3 - h, 6.8, b);
    for (std::size_t k = 0; k < a.values.size(); ++k) {
        worst_x = std::max(worst_x, std::fabs((a.values[k] - b.values[k]) / (2 * h) - dx.values[k]));
    }
    window_values(SpotModel(GaussianSpot{1.2 + h}), 7.3, 6.8, a);
    window_values(SpotModel(GaussianSpot{1.2 - h}), 7.3, 6.8, b);
    for (std::size_t k = 0; k < a.values.size(); ++k) {
        worst_w = std::max(worst_w, std::fabs((a.values[k] - b.values[k]) / (2 * h) - dw.values[k]));
    }
    EXPECT_LT(worst_x, 1e-8);
    EXPECT_LT(worst_w, 1e-8);
    // Sanity: the derivative is not identically zero.
    double mag = 0.0;
    for (const double v : dx.values) mag += std::fabs(v);
    EXPECT_GT(mag, 0.1);
    EXPECT_LT(mag, 10.0);
}

TEST(SupportSpotModel, SharpDiscFluxAndSymmetry) {
    // A sharp disc is not band-limited, so the first moment of its pixel
    // integrals has a real sampling S-curve (several 1e-3 px for R = 2.5);
    // only at the symmetric phases 0 and 1/2 must it be exact.
    const SpotModel model(DiscSpot{2.5, 0.0});
    for (const double phase : {0.0, 0.5}) {
        PixelPatch p;
        model.integrate(30.0 + phase, 30.0 + phase, p);
        const Moments m = moments(p);
        EXPECT_NEAR(m.sum, 1.0, 2e-3);
        EXPECT_NEAR(m.x, 30.0 + phase, 1e-12);
        EXPECT_NEAR(m.y, 30.0 + phase, 1e-12);
    }
}

TEST(SupportSpotModel, SharpDiscSupersamplingHasConverged) {
    // 16 x 16 sub-squares against 64 x 64: pixel values and centroid agree.
    const SpotModel coarse(DiscSpot{2.5, 0.0}, 16);
    const SpotModel fine(DiscSpot{2.5, 0.0}, 64);
    const double flat = 1.0 / (std::numbers::pi * 2.5 * 2.5);
    for (const double phase : {0.21, 0.77}) {
        PixelPatch a;
        PixelPatch b;
        coarse.integrate(30.0 + phase, 30.0 + 0.4 * phase, a);
        fine.integrate(30.0 + phase, 30.0 + 0.4 * phase, b);
        ASSERT_EQ(a.values.size(), b.values.size());
        double worst = 0.0;
        for (std::size_t k = 0; k < a.values.size(); ++k) {
            worst = std::max(worst, std::fabs(a.values[k] - b.values[k]));
        }
        EXPECT_LT(worst, 0.01 * flat);
        EXPECT_NEAR(moments(a).sum, 1.0, 2e-3);
        // The linear coverage ramp is not exact: 16 x 16 is within 5e-4 px
        // (1% of the tracker's 0.05 px budget) of the converged centroid.
        EXPECT_NEAR(moments(a).x, moments(b).x, 5e-4);
        EXPECT_NEAR(moments(a).y, moments(b).y, 5e-4);
    }
}

TEST(SupportSpotModel, BlurredDiscFluxAndCentroid) {
    const SpotModel model(DiscSpot{2.0, 0.6});
    for (const double phase : {0.0, 0.33, 0.5, 0.9}) {
        PixelPatch p;
        model.integrate(12.0 + phase, 9.0 - phase, p);
        const Moments m = moments(p);
        EXPECT_NEAR(m.sum, 1.0, 1e-3);
        EXPECT_NEAR(m.x, 12.0 + phase, 2e-4);
        EXPECT_NEAR(m.y, 9.0 - phase, 2e-4);
    }
}

TEST(SupportSpotModel, BlurredDiscApproachesSharpDisc) {
    // A tiny blur changes a pixel-integrated disc very little.
    const SpotModel sharp(DiscSpot{3.0, 0.0});
    const SpotModel soft(DiscSpot{3.0, 0.05});
    PixelPatch a;
    PixelPatch b;
    sharp.integrate(5.2, 5.6, a);
    soft.integrate(5.2, 5.6, b);
    double worst = 0.0;
    for (int y = b.y0; y < b.y0 + b.height; ++y) {
        for (int x = b.x0; x < b.x0 + b.width; ++x) {
            const bool in_a = x >= a.x0 && x < a.x0 + a.width && y >= a.y0 && y < a.y0 + a.height;
            worst = std::max(worst, std::fabs((in_a ? a.at(x, y) : 0.0) - b.at(x, y)));
        }
    }
    const double flat = 1.0 / (std::numbers::pi * 9.0);
    EXPECT_LT(worst, 0.05 * flat);
    EXPECT_GT(worst, 1e-6 * flat);  // but it does change it
}

TEST(SupportSpotModel, PeakFractionOfAWideGaussian) {
    // For sigma >> 1 px the central pixel holds about 1 / (2 pi sigma^2).
    const SpotModel model(GaussianSpot{4.0});
    const double expected = 1.0 / (2.0 * std::numbers::pi * 16.0);
    EXPECT_NEAR(model.peak_fraction(), expected, 0.01 * expected);
}

TEST(SupportSpotModel, RejectsBadShapes) {
    EXPECT_THROW(SpotModel(GaussianSpot{0.0}), std::invalid_argument);
    EXPECT_THROW(SpotModel(DiscSpot{-1.0, 0.0}), std::invalid_argument);
    EXPECT_THROW(SpotModel(DiscSpot{1.0, -0.1}), std::invalid_argument);
    EXPECT_THROW(SpotModel(GaussianSpot{1.0}, 0), std::invalid_argument);
}

}  // namespace
}  // namespace emask::test_support
