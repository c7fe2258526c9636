// The tracker's state machine: ids, lost / reacquired, conflicts, merges and
// the input edge cases of the public API.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "emask/tracker/tracker.hpp"
#include "synthetic.hpp"

namespace emask::tracker::unit {
namespace {

constexpr int kW = 96;
constexpr int kH = 80;

Image<std::uint8_t> frame_with(const std::vector<SpotSpec>& spots, std::uint64_t seed = 1) {
    return render<std::uint8_t>(kW, kH, spots, {8, 0.02, 0.01, 1.0, seed});
}

const Spot& by_id(std::span<const Spot> spots, std::uint16_t id) {
    for (const Spot& s : spots)
        if (s.id == id) return s;
    ADD_FAILURE() << "no spot with id " << id;
    return spots.front();
}

TEST(Tracker, ToStringNamesEveryStateAndError) {
    EXPECT_STREQ(to_string(SpotState::kTracked), "tracked");
    EXPECT_STREQ(to_string(SpotState::kLost), "lost");
    EXPECT_STREQ(to_string(SpotState::kReacquired), "reacquired");
    EXPECT_STREQ(to_string(TrackerError::kNone), "none");
    EXPECT_STREQ(to_string(TrackerError::kDuplicateId), "duplicate seed id");
    EXPECT_STREQ(to_string(TrackerError::kTooManySeeds), "too many seeds");
    EXPECT_STREQ(to_string(TrackerError::kBadCoordinate), "bad seed coordinate");
    EXPECT_STREQ(to_string(TrackerError::kFrameTooLarge), "frame larger than reserved");
}

TEST(Tracker, SeedsAreValidated) {
    TrackerConfig cfg;
    cfg.max_spots = 2;
    Tracker t(cfg);
    std::size_t bad = 99;
    const Seed three[] = {{1, 10, 10}, {2, 20, 20}, {3, 30, 30}};
    EXPECT_EQ(t.set_seeds(three, &bad), TrackerError::kTooManySeeds);
    const Seed dup[] = {{4, 10, 10}, {4, 20, 20}};
    EXPECT_EQ(t.set_seeds(dup, &bad), TrackerError::kDuplicateId);
    EXPECT_EQ(bad, 1u);
    const Seed nan[] = {{1, 10, 10}, {2, std::numeric_limits<double>::quiet_NaN(), 20}};
    EXPECT_EQ(t.set_seeds(nan, &bad), TrackerError::kBadCoordinate);
    EXPECT_EQ(bad, 1u);
    EXPECT_TRUE(t.spots().empty());  // nothing changed on error
    const Seed ok[] = {{7, 10, 10}, {9, 20, 20}};
    EXPECT_EQ(t.set_seeds(ok), TrackerError::kNone);
    ASSERT_EQ(t.spots().size(), 2u);
    EXPECT_EQ(t.spots()[0].id, 7);
    EXPECT_EQ(t.spots()[1].id, 9);

    const Seed outside[] = {{1, 10, 10}, {2, 96.0, 10}};
    EXPECT_EQ(check_seeds(outside, kW, kH, &bad), TrackerError::kBadCoordinate);
    EXPECT_EQ(bad, 1u);
    EXPECT_EQ(Tracker::check_seeds(outside, 97, kH), TrackerError::kNone);
    const Seed neg[] = {{1, -0.6, 10}};
    EXPECT_EQ(check_seeds(neg, kW, kH), TrackerError::kBadCoordinate);
    const Seed edge[] = {{1, -0.5, 79.49}};
    EXPECT_EQ(check_seeds(edge, kW, kH), TrackerError::kNone);
}

TEST(Tracker, OperatorSeedsAFewPixelsOffAreRefinedOnTheFirstFrame) {
    const std::vector<SpotSpec> truth = {
        {20.3, 20.6, 1.6, 180}, {60.7, 30.2, 1.6, 150}, {40.1, 60.9, 1.6, 200}};
    const auto img = frame_with(truth);
    Tracker t;
    const Seed seeds[] = {{10, 22.5, 18.9}, {11, 58.0, 31.5}, {12, 41.5, 63.0}};
    ASSERT_EQ(t.set_seeds(seeds), TrackerError::kNone);
    const auto out = t.track(img.view());
    ASSERT_EQ(out.size(), 3u);
    for (std::size_t i = 0; i < 3; ++i) {
        EXPECT_EQ(out[i].id, seeds[i].id);
        EXPECT_EQ(out[i].state, SpotState::kTracked);
        EXPECT_NEAR(out[i].x_px, truth[i].x_px, 0.05);
        EXPECT_NEAR(out[i].y_px, truth[i].y_px, 0.05);
        EXPECT_GT(out[i].intensity, 0.8 * truth[i].peak_dn * 2 * 3.14159 * 1.6 * 1.6);
        EXPECT_GT(out[i].snr, 20);
        EXPECT_NEAR(out[i].size_px, std::sqrt(2 * (1.6 * 1.6 + 1.0 / 12)), 0.15);
        EXPECT_GT(out[i].roundness, 0.8);
        EXPECT_GE(out[i].iterations, 1);
        EXPECT_EQ(out[i].frames_lost, 0u);
        EXPECT_EQ(out[i].frames_seen, 1u);
    }
}

TEST(Tracker, MovingSpotsKeepTheirIdsUnderConstantVelocity) {
    Tracker t;
    const Seed seeds[] = {{1, 20, 20}, {2, 50, 40}};
    ASSERT_EQ(t.set_seeds(seeds), TrackerError::kNone);
    for (int f = 0; f < 30; ++f) {
        const std::vector<SpotSpec> truth = {{20 + 1.3 * f, 20 + 0.4 * f, 1.5, 180},
                                             {50 - 0.9 * f, 40 + 0.7 * f, 1.5, 160}};
        const auto out = t.track(frame_with(truth, 100 + f).view());
        for (int i = 0; i < 2; ++i) {
            ASSERT_NE(out[i].state, SpotState::kLost) << "frame " << f;
            EXPECT_NEAR(out[i].x_px, truth[i].x_px, 0.1) << "frame " << f;
            EXPECT_NEAR(out[i].y_px, truth[i].y_px, 0.1) << "frame " << f;
        }
    }
}

TEST(Tracker, AVanishedSpotIsLostWithItsLastPositionThenReacquiredUnderTheSameId) {
    Tracker t;
    const Seed seeds[] = {{5, 30, 30}, {6, 60, 50}};
    ASSERT_EQ(t.set_seeds(seeds), TrackerError::kNone);
    const SpotSpec a{30.2, 30.4, 1.5, 180};
    const SpotSpec b{60.6, 50.1, 1.5, 180};
    t.track(frame_with({a, b}, 1).view());
    t.track(frame_with({a, b}, 2).view());
    const double last_x = t.spots()[1].x_px;
    const double last_y = t.spots()[1].y_px;
    for (int f = 0; f < 5; ++f) {  // spot 6 blinks
        const auto out = t.track(frame_with({a}, 10 + f).view());
        EXPECT_EQ(by_id(out, 5).state, SpotState::kTracked);
        const Spot& s = by_id(out, 6);
        EXPECT_EQ(s.state, SpotState::kLost);
        EXPECT_EQ(s.x_px, last_x);  // never invented
        EXPECT_EQ(s.y_px, last_y);
        EXPECT_EQ(s.intensity, 0.0);
        EXPECT_EQ(s.frames_lost, static_cast<std::uint32_t>(f + 1));
    }
    const SpotSpec b_moved{61.4, 49.5, 1.5, 180};  // back, a little further on
    auto out = t.track(frame_with({a, b_moved}, 20).view());
    EXPECT_EQ(by_id(out, 6).state, SpotState::kReacquired);
    EXPECT_NEAR(by_id(out, 6).x_px, b_moved.x_px, 0.1);
    EXPECT_NEAR(by_id(out, 6).y_px, b_moved.y_px, 0.1);
    EXPECT_EQ(by_id(out, 6).frames_lost, 0u);
    out = t.track(frame_with({a, b_moved}, 21).view());
    EXPECT_EQ(by_id(out, 6).state, SpotState::kTracked);
}

TEST(Tracker, TwoSeedsOnOneSpotNeverBothHoldIt) {
    Tracker t;
    const Seed seeds[] = {{1, 40, 40}, {2, 41.5, 40.5}};
    ASSERT_EQ(t.set_seeds(seeds), TrackerError::kNone);
    for (int f = 0; f < 4; ++f) {
        const auto out = t.track(frame_with({{40.3, 40.2, 1.5, 180}}, f).view());
        const int holding = (out[0].state != SpotState::kLost) + (out[1].state != SpotState::kLost);
        EXPECT_EQ(holding, 1) << "frame " << f;
    }
}

TEST(Tracker, AnIdWhoseSpotVanishesDoesNotSlideOntoItsNeighbour) {
    Tracker t;
    const Seed seeds[] = {{1, 30, 30}, {2, 39, 30}};
    ASSERT_EQ(t.set_seeds(seeds), TrackerError::kNone);
    const SpotSpec a{30, 30, 1.5, 180}, b{39, 30, 1.5, 180};  // 6 sigma apart: tails touch
    for (int f = 0; f < 3; ++f) t.track(frame_with({a, b}, f).view());
    for (int f = 0; f < 3; ++f) {
        const auto out = t.track(frame_with({a}, 10 + f).view());
        EXPECT_EQ(by_id(out, 1).state, SpotState::kTracked);
        EXPECT_NEAR(by_id(out, 1).x_px, 30, 0.1);
        EXPECT_EQ(by_id(out, 2).state, SpotState::kLost);
        EXPECT_NEAR(by_id(out, 2).x_px, 39, 0.1);
    }
}

TEST(Tracker, SpotsThatMergeAreFlaggedAndOnlyOneIdHoldsTheBlob) {
    Tracker t;
    const Seed seeds[] = {{1, 30, 40}, {2, 50, 40}};
    ASSERT_EQ(t.set_seeds(seeds), TrackerError::kNone);
    bool saw_merged = false;
    for (int f = 0; f <= 10; ++f) {
        const double d = 10.0 - f;  // half-separation, px: 10 ... 0
        const auto out = t.track(frame_with({{40 - d, 40, 1.5, 120}, {40 + d, 40, 1.5, 120}}, f).view());
        if (out[0].state != SpotState::kLost && out[1].state != SpotState::kLost) {
            const double sep = std::fabs(out[0].x_px - out[1].x_px);
            EXPECT_GT(sep, 1.0) << "frame " << f << ": two ids on one spot";
        }
        if ((out[0].flags | out[1].flags) & spot_flags::kMerged) saw_merged = true;
    }
    EXPECT_TRUE(saw_merged);
}

TEST(Tracker, EmptyAndBlackFramesMarkEverySpotLostAndNeverCrash) {
    Tracker t;
    const Seed seeds[] = {{1, 20, 20}, {2, 40, 40}};
    ASSERT_EQ(t.set_seeds(seeds), TrackerError::kNone);
    t.track(frame_with({{20, 20, 1.5, 180}, {40, 40, 1.5, 180}}).view());
    auto out = t.track(Gray8View{});
    EXPECT_EQ(out[0].state, SpotState::kLost);
    EXPECT_EQ(out[1].state, SpotState::kLost);
    const auto black = render<std::uint8_t>(kW, kH, {}, {0, 0, 0, 0, 1});
    out = t.track(black.view());
    EXPECT_EQ(out[0].state, SpotState::kLost);
    EXPECT_EQ(out[1].state, SpotState::kLost);
    EXPECT_EQ(out[0].frames_lost, 2u);
    const auto black16 = render<std::uint16_t>(kW, kH, {}, {0, 0, 0, 0, 1});
    out = t.track(black16.view());
    EXPECT_EQ(out[1].state, SpotState::kLost);
    EXPECT_NEAR(out[0].x_px, 20, 0.1);  // still the last known position
}

TEST(Tracker, TinyFramesSeedsOutsideAndNoSeedsAreHandled) {
    Tracker none;
    EXPECT_TRUE(none.track(frame_with({}).view()).empty());
    const auto tiny = render<std::uint8_t>(3, 2, {{1, 1, 0.8, 200}}, {0, 0, 0, 0, 1});
    Tracker t;
    const Seed seeds[] = {{1, 1, 1}, {2, 500, 500}, {3, -40, 2}};
    ASSERT_EQ(t.set_seeds(seeds), TrackerError::kNone);
    const auto out = t.track(tiny.view());
    ASSERT_EQ(out.size(), 3u);
    EXPECT_EQ(out[1].state, SpotState::kLost);
    EXPECT_EQ(out[1].x_px, 500);
    EXPECT_EQ(out[2].state, SpotState::kLost);
    EXPECT_NE(out[0].state, SpotState::kReacquired);
}

TEST(Tracker, BorderSpotsAreFlaggedNearEdge) {
    Tracker t;
    const Seed seeds[] = {{1, 1.5, 40}, {2, 48, 40}};
    ASSERT_EQ(t.set_seeds(seeds), TrackerError::kNone);
    const auto out = t.track(frame_with({{1.0, 40.3, 1.5, 180}, {48, 40, 1.5, 180}}).view());
    ASSERT_NE(out[0].state, SpotState::kLost);
    EXPECT_TRUE(out[0].flags & spot_flags::kNearEdge);
    EXPECT_FALSE(out[1].flags & spot_flags::kNearEdge);
    EXPECT_NEAR(out[0].x_px, 1.0, 0.15);
}

TEST(Tracker, SixteenBitFramesAndAFixedWindowWork) {
    TrackerConfig cfg;
    cfg.window_radius_px = 5;
    Tracker t(cfg);
    const Seed seeds[] = {{3, 30, 30}};
    ASSERT_EQ(t.set_seeds(seeds), TrackerError::kNone);
    const auto img = render<std::uint16_t>(64, 64, {{30.4, 29.7, 1.4, 3000}}, {100, 0, 0, 4, 1});
    const auto out = t.track(img.view());
    EXPECT_EQ(out[0].state, SpotState::kTracked);
    EXPECT_NEAR(out[0].x_px, 30.4, 0.02);
    EXPECT_NEAR(out[0].y_px, 29.7, 0.02);
    EXPECT_NEAR(out[0].background, 100, 2);
}

TEST(Detection, FindsSpotsInRasterOrderAndRejectsHotPixelsAndGlints) {
    // Four spots, out of raster order in the list.
    const std::vector<SpotSpec> spots = {
        {70.4, 60.2, 1.6, 150}, {20.6, 15.3, 1.6, 170}, {60.1, 15.8, 1.6, 120}, {30.3, 55.7, 1.6, 200}};
    auto img = frame_with(spots, 7);
    // Hot pixels: single bright pixels.
    img.at(45, 40) = 255;
    img.at(10, 70) = 200;
    // A glint: a thin bright streak (not round).
    for (int x = 40; x <= 55; ++x) {
        img.at(x, 30) = 220;
        img.at(x, 31) = 120;
    }
    Tracker t;
    t.reserve(kW, kH);
    ASSERT_EQ(t.detect_and_seed(img.view()), 4u);
    const auto seeded = t.spots();
    const double order[4][2] = {{20.6, 15.3}, {60.1, 15.8}, {30.3, 55.7}, {70.4, 60.2}};  // raster order
    for (std::size_t i = 0; i < 4; ++i) {
        EXPECT_EQ(seeded[i].id, i);
        EXPECT_NEAR(seeded[i].x_px, order[i][0], 0.05);
        EXPECT_NEAR(seeded[i].y_px, order[i][1], 0.05);
    }
    const DetectionStats& st = t.detection_stats();
    EXPECT_EQ(st.accepted, 4u);
    EXPECT_GE(st.components, 7u);  // 4 spots + 2 hot pixels + the glint
    EXPECT_GE(st.rejected_area + st.rejected_peak, 2u);
    EXPECT_GE(st.rejected_shape, 1u);
    EXPECT_EQ(st.overflow_runs, 0u);
    EXPECT_NEAR(st.background_dn, 8.5, 1.5);
    EXPECT_GT(st.noise_dn, 0.4);
    EXPECT_LT(st.noise_dn, 2.0);
    // The seeded spots track on the same frame.
    const auto out = t.track(img.view());
    for (const Spot& s : out) EXPECT_EQ(s.state, SpotState::kTracked);
}

TEST(Detection, KeepsTheBrightestWhenThereAreMoreThanMaxSpots) {
    TrackerConfig cfg;
    cfg.max_spots = 2;
    Tracker t(cfg);
    const auto img =
        frame_with({{20, 20, 1.5, 60}, {50, 20, 1.5, 200}, {20, 50, 1.5, 180}, {50, 50, 1.5, 90}});
    ASSERT_EQ(t.detect_and_seed(img.view()), 2u);
    EXPECT_NEAR(t.spots()[0].x_px, 50, 0.1);  // (50,20) then (20,50): raster order of the two brightest
    EXPECT_NEAR(t.spots()[1].x_px, 20, 0.1);
    EXPECT_NEAR(t.spots()[1].y_px, 50, 0.1);
}

TEST(Detection, BlackEmptyAndUnreservedFramesAreHandled) {
    Tracker t;
    const auto black = render<std::uint8_t>(kW, kH, {}, {0, 0, 0, 0, 1});
    EXPECT_EQ(t.detect_and_seed(black.view()), 0u);
    EXPECT_TRUE(t.spots().empty());
    EXPECT_EQ(t.detect_and_seed(Gray8View{}), 0u);
    // No reserve(): the scratch grows for a larger frame (documented).
    const auto big = render<std::uint16_t>(300, 200, {{150, 100, 1.8, 2000}}, {100, 0, 0, 3, 2});
    EXPECT_EQ(t.detect_and_seed(big.view()), 1u);
    const auto tiny = render<std::uint8_t>(4, 3, {{2, 1, 0.8, 200}}, {0, 0, 0, 0, 1});
    EXPECT_LE(t.detect_and_seed(tiny.view()), 1u);
}

TEST(Tracker, MoveKeepsTheState) {
    Tracker a;
    const Seed seeds[] = {{3, 30, 30}};
    ASSERT_EQ(a.set_seeds(seeds), TrackerError::kNone);
    Tracker b(std::move(a));
    EXPECT_EQ(b.spots().size(), 1u);
    Tracker c;
    c = std::move(b);
    EXPECT_EQ(c.spots()[0].id, 3);
    EXPECT_EQ(c.config().max_spots, TrackerConfig{}.max_spots);
}

}  // namespace
}  // namespace emask::tracker::unit
