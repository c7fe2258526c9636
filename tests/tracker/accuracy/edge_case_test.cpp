// Frames the tracker must survive: black, empty, spots at the border and a
// spot leaving the frame.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "accuracy_harness.hpp"

namespace emask::tracker::accuracy {
namespace {

namespace ts = emask::test_support;

std::vector<Seed> grid_seeds(int n, int width, int height) {
    std::vector<Seed> seeds;
    for (int i = 0; i < n; ++i) {
        seeds.push_back({static_cast<std::uint16_t>(i), 20.0 + (i % 4) * (width - 40) / 3.0,
                         20.0 + (i / 4) * (height - 40) / 3.0});
    }
    return seeds;
}

TEST(TrackerAccuracyEdge, BlackFramesMarkEverySpotLost) {
    constexpr int kW = 320;
    constexpr int kH = 240;
    const std::vector<std::uint8_t> black8(static_cast<std::size_t>(kW) * kH, 0);
    const std::vector<std::uint16_t> black16(static_cast<std::size_t>(kW) * kH, 0);
    Tracker tracker;
    tracker.reserve(kW, kH);
    const auto seeds = grid_seeds(16, kW, kH);
    ASSERT_EQ(tracker.set_seeds(seeds), TrackerError::kNone);
    for (int k = 0; k < 3; ++k) {
        const auto a = tracker.track(Gray8View(black8.data(), kW, kH, kW));
        ASSERT_EQ(a.size(), seeds.size());
        for (std::size_t i = 0; i < a.size(); ++i) {
            EXPECT_EQ(a[i].state, SpotState::kLost);
            EXPECT_EQ(a[i].id, seeds[i].id);
            EXPECT_TRUE(std::isfinite(a[i].x_px) && std::isfinite(a[i].y_px));
            EXPECT_EQ(a[i].intensity, 0.0);
        }
        const auto b = tracker.track(Gray16View(black16.data(), kW, kH, kW * 2));
        for (const Spot& sp : b) EXPECT_EQ(sp.state, SpotState::kLost);
    }
    // An empty view too.
    for (const Spot& sp : tracker.track(Gray8View{})) EXPECT_EQ(sp.state, SpotState::kLost);
    // Detection on black finds nothing and does not crash.
    EXPECT_EQ(tracker.detect_and_seed(Gray8View(black8.data(), kW, kH, kW)), 0u);
    EXPECT_EQ(tracker.detect_and_seed(Gray16View(black16.data(), kW, kH, kW * 2)), 0u);
}

ts::Scene border_scene(const std::vector<ts::PointPx>& at, int frames) {
    const Condition c = reference_condition();
    ts::Scene s;
    s.width_px = 200;
    s.height_px = 150;
    s.row_padding_px = 4;
    s.frame_count = frames;
    s.seed = 606;
    s.sensor = {16, c.gain_e_per_dn, c.read_noise_e, c.black_level_dn, c.saturation_dn, true};
    s.background = c.background;
    const ts::SpotShape shape = ts::GaussianSpot{1.8};
    for (std::size_t i = 0; i < at.size(); ++i) {
        ts::SpotSpec spot;
        spot.id = static_cast<std::uint16_t>(i);
        spot.shape = shape;
        spot.flux_dn = ts::flux_for_peak(shape, 1000.0);
        spot.trajectory.start = at[i];
        s.spots.push_back(spot);
    }
    return s;
}

TEST(TrackerAccuracyEdge, SpotsAtTheBorderAreTrackedAndFlagged) {
    // Left edge, top-left corner, right edge, bottom edge: 1.5-3 px from the
    // edge, so 1-2 sigma of the spot is cut off.
    const std::vector<ts::PointPx> at = {
        {2.0, 70.3}, {2.6, 2.4}, {196.8, 40.2}, {100.4, 147.5}, {100.2, 75.6}};
    const ts::SceneRenderer renderer(border_scene(at, 5));
    Tracker tracker;
    tracker.reserve(200, 150);
    for (int k = 0; k < 5; ++k) {
        const ts::Frame f = renderer.render(k);
        if (k == 0) {
            ASSERT_EQ(tracker.set_seeds(seeds_from_truth(f.truth, 0.4, 0.3)), TrackerError::kNone);
        }
        const auto spots = track_frame(tracker, f);
        ASSERT_EQ(spots.size(), at.size());
        for (std::size_t i = 0; i < spots.size(); ++i) {
            const Spot& sp = spots[i];
            ASSERT_NE(sp.state, SpotState::kLost) << "frame " << k << " spot " << i;
            EXPECT_TRUE(std::isfinite(sp.x_px) && std::isfinite(sp.y_px));
            const double err = std::hypot(sp.x_px - at[i].x_px, sp.y_px - at[i].y_px);
            EXPECT_LT(err, 0.5) << "frame " << k << " spot " << i << " at (" << sp.x_px << ", " << sp.y_px
                                << ")";
            const bool edge = i + 1 < at.size();
            EXPECT_EQ((sp.flags & spot_flags::kNearEdge) != 0, edge) << "spot " << i;
            if (k == 4) report("border.spot" + std::to_string(i) + ".error_px", err);
        }
    }
}

TEST(TrackerAccuracyEdge, ASpotLeavingTheFrameIsLostWithoutInventedPositions) {
    ts::Scene s = border_scene({{12.0, 60.2}, {120.3, 80.7}}, 20);
    s.spots[0].trajectory.vx_px_per_frame = -1.0;  // gone (centre past -4 px) after ~16 frames
    const ts::SceneRenderer renderer(s);
    Tracker tracker;
    tracker.reserve(200, 150);
    bool lost_seen = false;
    Spot last{};
    for (int k = 0; k < s.frame_count; ++k) {
        const ts::Frame f = renderer.render(k);
        if (k == 0) {
            ASSERT_EQ(tracker.set_seeds(seeds_from_truth(f.truth, 0.0, 0.0)), TrackerError::kNone);
        }
        const auto spots = track_frame(tracker, f);
        ASSERT_EQ(spots.size(), 2u);
        EXPECT_NE(spots[1].state, SpotState::kLost) << "the other spot is unaffected, frame " << k;
        const Spot& sp = spots[0];
        EXPECT_TRUE(std::isfinite(sp.x_px) && std::isfinite(sp.y_px));
        EXPECT_GE(sp.x_px, -0.5);
        EXPECT_LT(sp.x_px, 199.5);
        if (sp.state == SpotState::kLost) {
            ASSERT_GT(k, 0) << "lost before it was ever found";
            EXPECT_EQ(sp.x_px, last.x_px) << "frame " << k;
            EXPECT_EQ(sp.y_px, last.y_px) << "frame " << k;
            lost_seen = true;
        } else {
            EXPECT_FALSE(lost_seen) << "reacquired a spot that left the frame, frame " << k;
            last = sp;
        }
    }
    EXPECT_TRUE(lost_seen);
}

}  // namespace
}  // namespace emask::tracker::accuracy
