// Full-frame detection: every spot found, hot pixels and a glint rejected,
// ids in raster order.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "accuracy_harness.hpp"

namespace emask::tracker::accuracy {
namespace {

namespace ts = emask::test_support;

double distance_to_nearest(const std::vector<ts::SpotTruth>& truth, double x, double y) {
    double best = 1e9;
    for (const auto& t : truth) best = std::min(best, std::hypot(x - t.x_px, y - t.y_px));
    return best;
}

// The benchmark's full 1456 x 1088 8-bit frame (or the 16-bit reference crop)
// with 64 spots, 24 hot pixels and an elongated glint.
ts::Scene detection_scene(int bits) {
    ts::Scene s;
    ts::Random rng(bits == 8 ? 501 : 502);
    if (bits == 8) {
        s.width_px = 1456;
        s.height_px = 1088;
        s.sensor = {8, 8.0, 3.0, 4.0, 255.0, true};
        s.background = {5.0, 0.004, 0.002};
    } else {
        const Condition c = reference_condition();
        s.width_px = c.width_px;
        s.height_px = c.height_px;
        s.sensor = {16, c.gain_e_per_dn, c.read_noise_e, c.black_level_dn, c.saturation_dn, true};
        s.background = c.background;
    }
    s.row_padding_px = 16;
    s.seed = 1000 + static_cast<std::uint64_t>(bits);
    const ts::SpotShape shape = ts::GaussianSpot{1.8};
    const double peak = bits == 8 ? 200.0 : 1000.0;
    s.spots =
        ts::grid_of_spots(64, s.width_px, s.height_px, 20, shape, ts::flux_for_peak(shape, peak), 3.0, rng);
    // Hot pixels: some at full scale, some at spot-peak level, all at least
    // 12 px from any spot.
    const auto truth = ts::SceneRenderer(s).truth(0);
    while (s.hot_pixels.size() < 24) {
        const int x = static_cast<int>(rng.uniform(2.0, s.width_px - 2.0));
        const int y = static_cast<int>(rng.uniform(2.0, s.height_px - 2.0));
        if (distance_to_nearest(truth, x, y) < 12.0) continue;
        const double full = s.sensor.saturation_dn;
        s.hot_pixels.push_back({x, y, s.hot_pixels.size() % 2 == 0 ? full : peak});
    }
    // A glint between two spots of the first rows: a streak 6 px x 0.8 px (RMS), 30 degrees.
    ts::Glint g;
    g.centre = {0.5 * (truth[9].x_px + truth[10].x_px), 0.5 * (truth[1].y_px + truth[9].y_px) + 0.3};
    g.sigma_major_px = 6.0;
    g.sigma_minor_px = 0.8;
    g.angle_rad = 0.5236;
    g.peak_dn = 1.1 * peak;
    s.glints.push_back(g);
    return s;
}

void check_detection(int bits) {
    const ts::SceneRenderer renderer(detection_scene(bits));
    const ts::Frame f = renderer.render(0);
    const auto& glint = renderer.scene().glints[0];
    Tracker tracker;
    tracker.reserve(f.width_px, f.height_px);
    const std::size_t n = detect_frame(tracker, f);
    const auto spots = tracker.spots();
    EXPECT_EQ(n, 64u);
    ASSERT_EQ(spots.size(), n);

    // Every truth has exactly one detection within 0.5 px; nothing else was seeded.
    std::vector<int> matched(f.truth.size(), 0);
    double worst = 0.0;
    for (const Spot& sp : spots) {
        const double d = distance_to_nearest(f.truth, sp.x_px, sp.y_px);
        EXPECT_LT(d, 0.5) << "seeded spot id " << sp.id << " at (" << sp.x_px << ", " << sp.y_px
                          << ") is no spot (glint at " << glint.centre.x_px << ", " << glint.centre.y_px
                          << ")";
        for (std::size_t j = 0; j < f.truth.size(); ++j) {
            if (std::hypot(sp.x_px - f.truth[j].x_px, sp.y_px - f.truth[j].y_px) < 0.5) ++matched[j];
        }
        worst = std::max(worst, d);
    }
    for (std::size_t j = 0; j < f.truth.size(); ++j) {
        EXPECT_EQ(matched[j], 1) << "truth id " << f.truth[j].id << " at (" << f.truth[j].x_px << ", "
                                 << f.truth[j].y_px << ")";
    }
    report("detection" + std::to_string(bits) + ".seeded", static_cast<double>(n));
    report("detection" + std::to_string(bits) + ".worst_seed_error_px", worst);

    // Ids 0..n-1 in raster order of the centroids: by pixel row, then by x.
    for (std::size_t i = 0; i < spots.size(); ++i) {
        EXPECT_EQ(spots[i].id, i);
        if (i == 0) continue;
        const long row_a = std::lround(spots[i - 1].y_px);
        const long row_b = std::lround(spots[i].y_px);
        EXPECT_TRUE(row_a < row_b || (row_a == row_b && spots[i - 1].x_px < spots[i].x_px))
            << "ids " << i - 1 << " and " << i << " are not in raster order";
    }

    // The seeded set tracks on the same frame.
    const auto tracked = track_frame(tracker, f);
    std::size_t found = 0;
    for (const Spot& sp : tracked) found += sp.state != SpotState::kLost ? 1 : 0;
    EXPECT_EQ(found, n);
}

TEST(TrackerAccuracyDetection, FindsEverySpotAndRejectsHotPixelsAndAGlint8Bit) { check_detection(8); }
TEST(TrackerAccuracyDetection, FindsEverySpotAndRejectsHotPixelsAndAGlint16Bit) { check_detection(16); }

}  // namespace
}  // namespace emask::tracker::accuracy
