// AngleHistory on hand-made samples: exact values, bounds, wraps, ring.
#include <gtest/gtest.h>

#include <cstdint>

#include "emask/drivers/angle_history.hpp"

namespace emask::drivers {
namespace {

AngleHistoryConfig config(std::uint32_t counts_per_turn = 3600, std::size_t capacity = 64) {
    AngleHistoryConfig c;
    c.capacity = capacity;
    c.counts_per_turn = counts_per_turn;  // 10 counts per degree: easy numbers
    c.max_extrapolation_us = 20'000;
    c.max_gap_us = 50'000;
    return c;
}

TEST(AngleHistoryTest, EmptyTooOldTooNew) {
    AngleHistory h(config());
    EXPECT_EQ(h.at(1000).error, AngleError::kEmpty);
    ASSERT_TRUE(h.push(1'000'000, 100));
    EXPECT_EQ(h.at(999'999).error, AngleError::kTooOld);
    // One sample: its own time only (no slope to extrapolate with).
    EXPECT_TRUE(h.at(1'000'000).ok());
    EXPECT_EQ(h.at(1'000'001).error, AngleError::kTooNew);
    ASSERT_TRUE(h.push(1'010'000, 200));
    EXPECT_EQ(h.at(1'030'001).error, AngleError::kTooNew);  // > 20 ms past the newest
    const AngleAt a = h.at(1'030'000);                      // exactly 20 ms: extrapolated
    ASSERT_TRUE(a.ok());
    EXPECT_TRUE(a.extrapolated);
    EXPECT_DOUBLE_EQ(a.angle_deg, 40.0);  // 200 + 2 * 100 counts
    EXPECT_STREQ(to_string(AngleError::kTooOld), "older than the position history");
}

TEST(AngleHistoryTest, LinearBetweenSamples) {
    AngleHistory h(config());
    ASSERT_TRUE(h.push(1'000'000, 0));
    ASSERT_TRUE(h.push(1'010'000, 100));
    ASSERT_TRUE(h.push(1'020'000, 300));
    AngleAt a = h.at(1'005'000);
    ASSERT_TRUE(a.ok());
    EXPECT_DOUBLE_EQ(a.angle_deg, 5.0);
    EXPECT_DOUBLE_EQ(a.velocity_deg_per_s, 1000.0);  // 100 counts = 10 deg per 10 ms
    EXPECT_FALSE(a.extrapolated);
    a = h.at(1'012'500);
    ASSERT_TRUE(a.ok());
    EXPECT_DOUBLE_EQ(a.angle_deg, 15.0);
    EXPECT_DOUBLE_EQ(h.at(1'020'000).angle_deg, 30.0);
    EXPECT_DOUBLE_EQ(h.at(1'000'000).angle_deg, 0.0);
}

TEST(AngleHistoryTest, GapsAndOutOfOrder) {
    AngleHistory h(config());
    ASSERT_TRUE(h.push(1'000'000, 0));
    ASSERT_TRUE(h.push(1'060'000, 600));  // 60 ms later: samples were lost
    EXPECT_EQ(h.at(1'030'000).error, AngleError::kGap);
    EXPECT_EQ(h.at(1'065'000).error, AngleError::kGap);  // extrapolating over a gap
    EXPECT_FALSE(h.push(1'060'000, 700));                // same time
    EXPECT_FALSE(h.push(1'050'000, 700));                // earlier
    EXPECT_EQ(h.stats().out_of_order, 2U);
    EXPECT_EQ(h.size(), 2U);
}

TEST(AngleHistoryTest, RingKeepsTheNewest) {
    AngleHistory h(config(3600, 4));
    for (int i = 0; i < 6; ++i) ASSERT_TRUE(h.push(1'000'000 + 10'000 * static_cast<MonotonicUs>(i), 10 * i));
    EXPECT_EQ(h.size(), 4U);
    EXPECT_EQ(h.stats().overwritten, 2U);
    EXPECT_EQ(h.oldest_us(), 1'020'000U);
    EXPECT_EQ(h.at(1'019'999).error, AngleError::kTooOld);
    EXPECT_DOUBLE_EQ(h.at(1'045'000).angle_deg, 4.5);
    h.clear();
    EXPECT_TRUE(h.empty());
    EXPECT_EQ(h.at(1'045'000).error, AngleError::kEmpty);
}

TEST(AngleHistoryTest, Unwraps32BitCounter) {
    AngleHistoryConfig c = config(1U << 20);
    AngleHistory h(c);
    const std::int32_t near_max = 2'147'483'392;  // INT32_MAX - 255
    ASSERT_TRUE(h.push(1'000'000, near_max));
    ASSERT_TRUE(h.push(1'010'000, static_cast<std::int32_t>(static_cast<std::uint32_t>(near_max) + 512U)));
    EXPECT_EQ(h.newest_counts(), 2'147'483'904LL);  // continuous, past INT32_MAX
    const AngleAt a = h.at(1'005'000);
    ASSERT_TRUE(a.ok());
    EXPECT_NEAR(a.angle_deg, (2'147'483'392.0 + 256.0) * 360.0 / (1U << 20), 1e-6);
    EXPECT_GE(a.wrapped_deg, 0.0);
    EXPECT_LT(a.wrapped_deg, 360.0);
}

TEST(AngleHistoryTest, UnwrapsPerTurnCounterBothWays) {
    AngleHistoryConfig c = config(3600);
    c.position_wraps_per_turn = true;
    AngleHistory h(c);
    ASSERT_TRUE(h.push(1'000'000, 3590));  // 359 deg
    ASSERT_TRUE(h.push(1'010'000, 10));    // 361 deg
    AngleAt a = h.at(1'010'000);
    EXPECT_DOUBLE_EQ(a.angle_deg, 361.0);
    EXPECT_DOUBLE_EQ(a.wrapped_deg, 1.0);
    a = h.at(1'005'000);
    EXPECT_DOUBLE_EQ(a.angle_deg, 360.0);
    EXPECT_DOUBLE_EQ(a.wrapped_deg, 0.0);
    ASSERT_TRUE(h.push(1'020'000, 3580));  // back to 358 deg
    EXPECT_DOUBLE_EQ(h.at(1'020'000).angle_deg, 358.0);
}

TEST(AngleHistoryTest, WrappedViewOfNegativeAngles) {
    EXPECT_DOUBLE_EQ(AngleHistory::wrap_deg(-10.0), 350.0);
    EXPECT_DOUBLE_EQ(AngleHistory::wrap_deg(720.5), 0.5);
    EXPECT_DOUBLE_EQ(AngleHistory::wrap_deg(-1e-18), 0.0);
    AngleHistory h(config());
    ASSERT_TRUE(h.push(1'000'000, -100));
    EXPECT_DOUBLE_EQ(h.at(1'000'000).angle_deg, -10.0);
    EXPECT_DOUBLE_EQ(h.at(1'000'000).wrapped_deg, 350.0);
}

TEST(AngleHistoryTest, CubicFollowsCurvatureWhereLinearCannot) {
    // p(t) = t^2 counts (t in ms, 10 ms samples): central differences are
    // exact slopes for a parabola, so the cubic is exact on inner intervals.
    AngleHistoryConfig c = config(3600);
    AngleHistory lin(c);
    c.interpolation = AngleInterpolation::kCubic;
    AngleHistory cub(c);
    for (int i = 0; i <= 10; ++i) {
        const MonotonicUs t = 1'000'000 + 10'000 * static_cast<MonotonicUs>(i);
        const auto p = static_cast<std::int32_t>(100 * i * i);  // (10 i)^2
        ASSERT_TRUE(lin.push(t, p));
        ASSERT_TRUE(cub.push(t, p));
    }
    const MonotonicUs t = 1'045'000;  // t = 45 ms: truth 2025 counts = 202.5 deg
    const AngleAt l = lin.at(t);
    const AngleAt q = cub.at(t);
    ASSERT_TRUE(l.ok());
    ASSERT_TRUE(q.ok());
    EXPECT_NEAR(q.angle_deg, 202.5, 1e-9);
    EXPECT_NEAR(q.velocity_deg_per_s, 9000.0, 1e-6);  // 2t counts/ms = 90 counts/ms
    EXPECT_NEAR(l.angle_deg, 205.0, 1e-9);            // the chord is 25 counts high
}

}  // namespace
}  // namespace emask::drivers
