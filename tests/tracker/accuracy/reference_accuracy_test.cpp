// Sub-pixel accuracy of the tracker against synthetic truth and against the
// Cramér–Rao bound of the same image model (docs/tracker-accuracy.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "accuracy_harness.hpp"

namespace emask::tracker::accuracy {
namespace {

// The requirements at the reference condition.
constexpr double kMaxRmsPx = 0.05;     // 2-D RMS error
constexpr double kMaxBiasPx = 0.005;   // per axis, a tenth of the RMS budget
constexpr double kMaxCrlbRatio = 1.5;  // RMS / bound, per axis

void print_result(const std::string& name, const AccuracyResult& r) {
    std::printf("%s: n=%zu lost=%zu saturated_px=%zu\n", name.c_str(), r.measurements, r.lost,
                r.saturated_pixels);
    report(name + ".rms_px", r.radial_rms_px);
    report(name + ".rms_x_px", r.x.rms_px);
    report(name + ".rms_y_px", r.y.rms_px);
    report(name + ".bias_x_px", r.x.bias_px);
    report(name + ".bias_y_px", r.y.bias_px);
    report(name + ".crlb_x_px", r.x.crlb_rms_px);
    report(name + ".crlb_y_px", r.y.crlb_rms_px);
    report(name + ".ratio_x", r.x.ratio());
    report(name + ".ratio_y", r.y.ratio());
    report(name + ".worst_error_px", r.worst_error_px);
}

TEST(TrackerAccuracy, ReferenceConditionMeetsTheRequirements) {
    const Condition c = reference_condition();
    const AccuracyResult r = measure_accuracy(c);
    print_result("reference", r);

    // Every spot measured in every frame after the first, and nothing clipped.
    const std::size_t expected = static_cast<std::size_t>(c.spot_count) * (c.frame_count - 1);
    ASSERT_EQ(r.lost, 0u);
    ASSERT_EQ(r.measurements, expected);
    ASSERT_EQ(r.saturated_pixels, 0u) << "the reference condition must not clip";

    // Accuracy. A zero error would mean the frames carry no noise.
    EXPECT_LE(r.radial_rms_px, kMaxRmsPx);
    EXPECT_GT(r.radial_rms_px, 0.0);
    EXPECT_LE(std::fabs(r.x.bias_px), kMaxBiasPx);
    EXPECT_LE(std::fabs(r.y.bias_px), kMaxBiasPx);

    // Efficiency. An estimator that beats the bound (beyond the sampling
    // error of an RMS over n measurements, ~1/sqrt(2n) relative; 3 SE
    // allowed) means the bound or the test is broken.
    const double slack = 3.0 / std::sqrt(2.0 * static_cast<double>(r.measurements));
    EXPECT_LE(r.x.ratio(), kMaxCrlbRatio);
    EXPECT_LE(r.y.ratio(), kMaxCrlbRatio);
    EXPECT_GE(r.x.ratio(), 1.0 - slack);
    EXPECT_GE(r.y.ratio(), 1.0 - slack);
}

// Other widths, discs and an 8-bit condition: reported, not required. The
// assertions only catch a tracker that falls apart (loses spots, or errors
// far beyond any reasonable precision).
TEST(TrackerAccuracy, ReportsWidthsDiscsAndEightBit) {
    struct Case {
        std::string name;
        Condition c;
    };
    std::vector<Case> cases;
    for (const double sigma : {0.8, 1.2, 1.8, 2.5}) {
        Condition c = reference_condition();
        c.shape = test_support::GaussianSpot{sigma};
        c.frame_count = 21;
        c.name = "gauss_sigma_" + fmt(sigma, 1);
        cases.push_back({c.name, c});
    }
    {
        Condition c = reference_condition();
        c.shape = test_support::DiscSpot{2.0, 0.0};
        c.frame_count = 21;
        cases.push_back({"disc_r2.0_sharp", c});
        c.shape = test_support::DiscSpot{2.5, 0.7};
        cases.push_back({"disc_r2.5_blur0.7", c});
    }
    {
        // The benchmark's 8-bit stream: peak 200 DN, 8 e-/DN, read 3 e-, ambient 5 DN.
        Condition c = reference_condition();
        c.bits_per_pixel = 8;
        c.saturation_dn = 255.0;
        c.peak_dn = 200.0;
        c.gain_e_per_dn = 8.0;
        c.black_level_dn = 4.0;
        c.background = {5.0, 0.004, 0.002};
        c.frame_count = 21;
        cases.push_back({"gauss_sigma_1.8_8bit", c});
    }
    std::printf("\n%-22s %8s %8s %8s %8s %8s %8s %7s %7s %5s\n", "condition", "rms_px", "rms_x", "bias_x",
                "bias_y", "crlb_x", "crlb_y", "ratio_x", "ratio_y", "lost");
    for (const auto& k : cases) {
        const AccuracyResult r = measure_accuracy(k.c);
        std::printf("%-22s %8.4f %8.4f %+8.4f %+8.4f %8.4f %8.4f %7.2f %7.2f %5zu\n", k.name.c_str(),
                    r.radial_rms_px, r.x.rms_px, r.x.bias_px, r.y.bias_px, r.x.crlb_rms_px, r.y.crlb_rms_px,
                    r.x.ratio(), r.y.ratio(), r.lost);
        RecordProperty(k.name + ".rms_px", fmt(r.radial_rms_px, 5));
        RecordProperty(k.name + ".bias_x_px", fmt(r.x.bias_px, 5));
        RecordProperty(k.name + ".bias_y_px", fmt(r.y.bias_px, 5));
        RecordProperty(k.name + ".ratio_x", fmt(r.x.ratio(), 3));
        RecordProperty(k.name + ".ratio_y", fmt(r.y.ratio(), 3));
        const std::size_t expected = static_cast<std::size_t>(k.c.spot_count) * (k.c.frame_count - 1);
        EXPECT_GE(r.measurements + r.lost, expected) << k.name;
        EXPECT_LE(r.lost, expected / 100) << k.name << ": more than 1% of the measurements lost";
        EXPECT_LT(r.radial_rms_px, 0.5) << k.name;
        EXPECT_GT(r.radial_rms_px, 0.0) << k.name;
    }
}

// Bias against sub-pixel phase: the S-curve. Nearly noise-free frames (read
// noise 0.5 DN, no shot noise) so that the systematic part shows; spots at
// x phases -0.5..0.5 in 1/16 px steps, y on a pixel centre.
TEST(TrackerAccuracy, ReportsBiasAgainstSubPixelPhase) {
    constexpr int kPhases = 16;
    constexpr int kRepeats = 4;
    constexpr int kFrames = 4;
    std::printf(
        "\nbias_x (px) against sub-pixel phase; trk = tracker, pln = Williams' plain iterated first moment\n"
        "(square window of half-size max(2, ceil(3 sigma)), true background subtracted)\n");
    std::printf("%7s", "phase");
    struct Shape {
        std::string label;
        test_support::SpotShape shape;
        double rms_px;  // per-axis RMS width, sets the plain moment's window
    };
    const std::vector<Shape> shapes = {{"g0.5", test_support::GaussianSpot{0.5}, 0.5},
                                       {"g0.8", test_support::GaussianSpot{0.8}, 0.8},
                                       {"g1.2", test_support::GaussianSpot{1.2}, 1.2},
                                       {"g1.8", test_support::GaussianSpot{1.8}, 1.8},
                                       {"disc2", test_support::DiscSpot{2.0, 0.0}, 1.0}};
    for (const auto& sh : shapes)
        std::printf("  %9s %9s", ("trk_" + sh.label).c_str(), ("pln_" + sh.label).c_str());
    std::printf("\n");
    std::vector<std::vector<double>> tracker_bias(shapes.size(), std::vector<double>(kPhases));
    std::vector<std::vector<double>> plain_bias(shapes.size(), std::vector<double>(kPhases));
    for (std::size_t si = 0; si < shapes.size(); ++si) {
        const double sigma = shapes[si].rms_px;
        test_support::Scene s;
        s.width_px = 512;
        s.height_px = 256;
        s.frame_count = kFrames;
        s.seed = 77;
        s.sensor.bits_per_pixel = 16;
        s.sensor.saturation_dn = 4095;
        s.sensor.gain_e_per_dn = 2.0;
        s.sensor.read_noise_e = 1.0;
        s.sensor.shot_noise = false;
        s.background = {20.0, 0.0, 0.0};
        const test_support::SpotShape shape = shapes[si].shape;
        const double flux = test_support::flux_for_peak(shape, 1000.0);
        for (int p = 0; p < kPhases; ++p) {
            for (int r = 0; r < kRepeats; ++r) {
                test_support::SpotSpec spot;
                spot.id = static_cast<std::uint16_t>(p * kRepeats + r);
                spot.shape = shape;
                spot.flux_dn = flux;
                spot.trajectory.start = {24.0 + 30.0 * p - 0.5 + static_cast<double>(p) / kPhases,
                                         40.0 + 50.0 * r};
                s.spots.push_back(spot);
            }
        }
        const test_support::SceneRenderer renderer(s);
        Tracker tracker;
        tracker.reserve(s.width_px, s.height_px);
        std::vector<double> sum_t(kPhases), sum_p(kPhases);
        std::vector<int> n_t(kPhases);
        for (int k = 0; k < kFrames; ++k) {
            const test_support::Frame f = renderer.render(k);
            if (k == 0) {
                ASSERT_EQ(tracker.set_seeds(seeds_from_truth(f.truth, 0.3, 0.2)), TrackerError::kNone);
            }
            const auto spots = track_frame(tracker, f);
            for (std::size_t i = 0; i < spots.size(); ++i) {
                const int p = static_cast<int>(i) / kRepeats;
                const auto& t = f.truth[i];
                if (k > 0 && spots[i].state != SpotState::kLost) {
                    sum_t[static_cast<std::size_t>(p)] += spots[i].x_px - t.x_px;
                    ++n_t[static_cast<std::size_t>(p)];
                }
                const PlainMoment pm =
                    plain_first_moment(f, t.x_px, t.y_px, static_cast<int>(std::ceil(3.0 * sigma)), 20.0, 8);
                sum_p[static_cast<std::size_t>(p)] += pm.x_px - t.x_px;
            }
        }
        for (int p = 0; p < kPhases; ++p) {
            const auto pp = static_cast<std::size_t>(p);
            ASSERT_GT(n_t[pp], 0) << shapes[si].label << ": every spot at phase " << p << " lost";
            tracker_bias[si][pp] = sum_t[pp] / n_t[pp];
            plain_bias[si][pp] = sum_p[pp] / (kFrames * kRepeats);
        }
    }
    for (int p = 0; p < kPhases; ++p) {
        std::printf("%+7.4f", -0.5 + static_cast<double>(p) / kPhases);
        for (std::size_t si = 0; si < shapes.size(); ++si) {
            std::printf("  %+9.4f %+9.4f", tracker_bias[si][static_cast<std::size_t>(p)],
                        plain_bias[si][static_cast<std::size_t>(p)]);
        }
        std::printf("\n");
    }
    for (std::size_t si = 0; si < shapes.size(); ++si) {
        double lo_t = 1e9, hi_t = -1e9, lo_p = 1e9, hi_p = -1e9;
        for (int p = 0; p < kPhases; ++p) {
            lo_t = std::min(lo_t, tracker_bias[si][static_cast<std::size_t>(p)]);
            hi_t = std::max(hi_t, tracker_bias[si][static_cast<std::size_t>(p)]);
            lo_p = std::min(lo_p, plain_bias[si][static_cast<std::size_t>(p)]);
            hi_p = std::max(hi_p, plain_bias[si][static_cast<std::size_t>(p)]);
        }
        report("scurve_peak_to_peak_px.tracker_" + shapes[si].label, hi_t - lo_t);
        report("scurve_peak_to_peak_px.plain_" + shapes[si].label, hi_p - lo_p);
        // Symmetry: at phase 0 (index 8) a pixel-centred spot is symmetric, so
        // any sound estimator is unbiased there to within the read noise.
        EXPECT_LT(std::fabs(tracker_bias[si][kPhases / 2]), 0.01) << shapes[si].label;
        EXPECT_LT(std::fabs(plain_bias[si][kPhases / 2]), 0.01) << shapes[si].label;
        EXPECT_LT(hi_t - lo_t, 0.5) << shapes[si].label;
    }
}

}  // namespace
}  // namespace emask::tracker::accuracy
