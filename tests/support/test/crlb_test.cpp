#include "emask/test_support/crlb.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace emask::test_support {
namespace {

// Pure shot noise, background known and zero, no quantisation: the textbook
// case of a photon-counting centroid.
CrlbModel shot_noise_only(double sigma, double flux_dn) {
    CrlbModel m;
    m.shape = GaussianSpot{sigma};
    m.flux_dn = flux_dn;
    m.x_px = 20.3;
    m.y_px = 17.85;
    m.background_dn = 0.0;
    m.gain_e_per_dn = 2.0;
    m.read_noise_e = 0.0;
    m.include_quantization = false;
    m.estimate_background = false;
    return m;
}

TEST(SupportCrlb, ShotNoiseLimitedBoundScalesAsOneOverSqrtFlux) {
    const CrlbResult a = cramer_rao_bound(shot_noise_only(1.8, 10000.0));
    const CrlbResult b = cramer_rao_bound(shot_noise_only(1.8, 40000.0));
    ASSERT_TRUE(a.valid);
    ASSERT_TRUE(b.valid);
    EXPECT_NEAR(b.sigma_x_px / a.sigma_x_px, 0.5, 1e-9);
    EXPECT_NEAR(b.sigma_y_px / a.sigma_y_px, 0.5, 1e-9);
}

TEST(SupportCrlb, WellSampledGaussianMatchesTheClosedForm) {
    // Poisson, no background: var(x) = (sigma^2 + a^2/12) / N_photons
    // (pixel a = 1; Mortensen et al. 2010 with b = 0). It holds within 1% even
    // for sigma = 0.5 px, at any phase.
    for (const double sigma : {0.5, 0.8, 1.5, 2.5, 4.0}) {
        const CrlbModel m = shot_noise_only(sigma, 20000.0);
        const CrlbResult r = cramer_rao_bound(m);
        ASSERT_TRUE(r.valid);
        const double photons = m.flux_dn * m.gain_e_per_dn;
        const double closed = std::sqrt((sigma * sigma + 1.0 / 12.0) / photons);
        EXPECT_NEAR(r.sigma_x_px / closed, 1.0, 0.01) << "sigma " << sigma;
        EXPECT_NEAR(r.sigma_y_px / closed, 1.0, 0.01) << "sigma " << sigma;
        // In this case the flux decouples from the position: its bound is Poisson's.
        EXPECT_NEAR(r.sigma_flux_dn, std::sqrt(m.flux_dn / m.gain_e_per_dn), 1e-6 * m.flux_dn);
    }
}

TEST(SupportCrlb, ReadNoiseLimitedGaussianMatchesTheClosedForm) {
    // White noise s_n (DN) only: I_xx = N^2 / s_n^2 * integral (df/dx)^2
    // = N^2 / (8 pi sigma^4 s_n^2) for a well-sampled Gaussian.
    CrlbModel m = shot_noise_only(3.0, 20000.0);
    m.shot_noise = false;
    m.read_noise_e = 8.0;  // 4 DN
    const CrlbResult r = cramer_rao_bound(m);
    ASSERT_TRUE(r.valid);
    const double s_n = 4.0;
    const double sigma = 3.0;
    const double closed = std::sqrt(8.0 * std::numbers::pi * std::pow(sigma, 4) * s_n * s_n) / m.flux_dn;
    EXPECT_NEAR(r.sigma_x_px / closed, 1.0, 0.02);
}

TEST(SupportCrlb, EstimatingNuisancesNeverHelps) {
    CrlbModel m = shot_noise_only(1.2, 5000.0);
    m.background_dn = 20.0;
    m.read_noise_e = 3.0;
    m.include_quantization = true;
    const CrlbResult known = cramer_rao_bound(m);
    m.estimate_background = true;
    const CrlbResult with_bg = cramer_rao_bound(m);
    m.estimate_width = true;
    const CrlbResult with_width = cramer_rao_bound(m);
    ASSERT_TRUE(known.valid && with_bg.valid && with_width.valid);
    EXPECT_GE(with_bg.sigma_x_px, known.sigma_x_px * (1 - 1e-12));
    EXPECT_GE(with_width.sigma_x_px, with_bg.sigma_x_px * (1 - 1e-12));
    EXPECT_GT(with_bg.sigma_background_dn, 0.0);
    EXPECT_GT(with_width.sigma_width_px, 0.0);
    // And background costs precision: more noise, larger bound.
    EXPECT_GT(with_bg.sigma_x_px, cramer_rao_bound(shot_noise_only(1.2, 5000.0)).sigma_x_px);
}

TEST(SupportCrlb, BorderClippingRaisesTheBound) {
    CrlbModel m = shot_noise_only(1.8, 10000.0);
    m.background_dn = 10.0;
    m.estimate_background = true;
    m.frame_width_px = 100;
    m.frame_height_px = 100;
    m.x_px = 50.2;
    m.y_px = 50.7;
    const CrlbResult inside = cramer_rao_bound(m);
    m.x_px = 1.2;  // part of the spot falls off the left edge
    const CrlbResult edge = cramer_rao_bound(m);
    ASSERT_TRUE(inside.valid && edge.valid);
    EXPECT_GT(edge.sigma_x_px, 1.05 * inside.sigma_x_px);
    EXPECT_LT(edge.sigma_x_px, 5.0 * inside.sigma_x_px);
    EXPECT_NEAR(edge.sigma_y_px / inside.sigma_y_px, 1.0, 0.3);
}

TEST(SupportCrlb, PhaseAverageOfAWideSpotEqualsThePointBound) {
    CrlbModel m = shot_noise_only(2.5, 10000.0);
    const CrlbResult point = cramer_rao_bound(m);
    const CrlbResult avg = cramer_rao_bound_phase_averaged(m, 6);
    ASSERT_TRUE(avg.valid);
    EXPECT_NEAR(avg.sigma_x_px / point.sigma_x_px, 1.0, 1e-3);
}

TEST(SupportCrlb, DiscBoundIsFiniteAndNearTheGaussianOfEqualRms) {
    // A disc of radius R has RMS radius per axis R/2; a Gaussian of that sigma
    // is located about as well (the disc somewhat better: its edges are sharp).
    CrlbModel m = shot_noise_only(1.0, 10000.0);
    m.shape = DiscSpot{3.0, 0.5};
    const CrlbResult disc = cramer_rao_bound(m);
    m.shape = GaussianSpot{std::sqrt(1.5 * 1.5 + 0.25)};
    const CrlbResult gauss = cramer_rao_bound(m);
    ASSERT_TRUE(disc.valid && gauss.valid);
    EXPECT_GT(disc.sigma_x_px, 0.3 * gauss.sigma_x_px);
    EXPECT_LT(disc.sigma_x_px, 1.2 * gauss.sigma_x_px);
}

TEST(SupportCrlb, NoPixelsNoBound) {
    CrlbModel m = shot_noise_only(1.0, 1000.0);
    m.frame_width_px = 10;
    m.frame_height_px = 10;
    m.x_px = 200.0;
    EXPECT_FALSE(cramer_rao_bound(m).valid);
}

}  // namespace
}  // namespace emask::test_support
