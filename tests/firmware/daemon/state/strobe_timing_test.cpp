// StrobeScheduler: phase/period estimation and pulse placement.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

#include "daemon/state/strobe_timing.hpp"

namespace emask::firmware::daemon {
namespace {

constexpr double kPeriod60HzUs = 1e6 / 60.0;  // 16666.67 us
constexpr std::uint32_t kExposureUs = 5000;
constexpr std::uint32_t kWidthUs = 1000;
constexpr std::uint32_t kLeadUs = 50;
constexpr std::uint64_t kT0Us = 1'000'000'000'000ULL;  // ~11.6 days of uptime: large stamps

// True mid-exposure time of frame `seq` of a clean 60 Hz camera, phase `phase_us`.
double true_mid_us(std::uint64_t seq, double phase_us = 0) {
    return static_cast<double>(kT0Us) + phase_us + static_cast<double>(seq) * kPeriod60HzUs;
}
drivers::MonotonicUs stamp(double t_us) { return static_cast<drivers::MonotonicUs>(std::llround(t_us)); }

// Where the rise for frame `seq` belongs: exposure start + (E - W)/2 - lead.
double ideal_rise_us(std::uint64_t seq, double phase_us = 0) {
    const double start = true_mid_us(seq, phase_us) - kExposureUs / 2.0;
    return start + (kExposureUs - kWidthUs) / 2.0 - kLeadUs;
}

StrobeScheduler configured() {
    StrobeScheduler scheduler;
    scheduler.configure(16'667, kExposureUs, kWidthUs, kLeadUs);
    return scheduler;
}

void feed_clean(StrobeScheduler& s, std::uint64_t first, std::uint64_t count, double phase_us = 0) {
    for (std::uint64_t seq = first; seq < first + count; ++seq)
        s.on_frame(seq, stamp(true_mid_us(seq, phase_us)));
}

// A "now" just after frame `seq` was delivered (its readout done).
drivers::MonotonicUs delivered_after(std::uint64_t seq, double phase_us = 0) {
    return stamp(true_mid_us(seq, phase_us) + 6000);
}

TEST(StateStrobeTiming, LocksAfterTwoFrames) {
    StrobeScheduler s = configured();
    EXPECT_FALSE(s.locked());
    EXPECT_FALSE(s.next_pulse(kT0Us).has_value());
    EXPECT_DOUBLE_EQ(s.period_us(), 16'667.0);  // nominal until locked
    s.on_frame(0, stamp(true_mid_us(0)));
    EXPECT_FALSE(s.locked());
    EXPECT_FALSE(s.next_pulse(delivered_after(0)).has_value());
    s.on_frame(1, stamp(true_mid_us(1)));
    EXPECT_TRUE(s.locked());
    const auto pulse = s.next_pulse(delivered_after(1));
    ASSERT_TRUE(pulse.has_value());
    EXPECT_EQ(pulse->for_sequence, 2U);
    EXPECT_NEAR(static_cast<double>(pulse->rise_us), ideal_rise_us(2), 2.0);
}

TEST(StateStrobeTiming, CleanSixtyHertzPredictsWithinOneMicrosecond) {
    StrobeScheduler s = configured();
    feed_clean(s, 0, 100);
    EXPECT_NEAR(s.period_us(), kPeriod60HzUs, 0.05);
    EXPECT_EQ(s.fitted_frames(), StrobeScheduler::kHistoryFrames);
    // The next ten exposures, each asked for just after the previous rise.
    drivers::MonotonicUs now = delivered_after(99);
    for (std::uint64_t seq = 100; seq < 110; ++seq) {
        const auto pulse = s.next_pulse(now);
        ASSERT_TRUE(pulse.has_value());
        EXPECT_EQ(pulse->for_sequence, seq);
        EXPECT_GT(pulse->rise_us, now);
        EXPECT_NEAR(static_cast<double>(pulse->rise_us), ideal_rise_us(seq), 1.0) << seq;
        now = pulse->rise_us;
    }
}

TEST(StateStrobeTiming, JitteredStampsPredictWithinFifteenMicroseconds) {
    // Uniform +-30 us on every stamp; the exposures themselves are exactly periodic. Checked
    // after a 2 s warm-up, for every frame of the next 10 s.
    constexpr std::uint64_t kWarmUpFrames = 120;
    StrobeScheduler s = configured();
    std::mt19937 rng(1234);
    std::uniform_int_distribution<int> jitter_us(-30, 30);
    double sum_sq = 0;
    int checks = 0;
    for (std::uint64_t seq = 0; seq < kWarmUpFrames + 600; ++seq) {
        s.on_frame(seq, stamp(true_mid_us(seq) + jitter_us(rng)));
        if (seq < kWarmUpFrames) continue;
        const auto pulse = s.next_pulse(delivered_after(seq));
        ASSERT_TRUE(pulse.has_value());
        ASSERT_EQ(pulse->for_sequence, seq + 1);
        const double error = static_cast<double>(pulse->rise_us) - ideal_rise_us(seq + 1);
        EXPECT_NEAR(error, 0.0, 15.0) << seq;
        sum_sq += error * error;
        ++checks;
    }
    EXPECT_EQ(s.fitted_frames(), StrobeScheduler::kHistoryFrames);  // no jitter was taken for a restart
    EXPECT_LT(std::sqrt(sum_sq / checks), 5.0);
    EXPECT_NEAR(s.period_us(), kPeriod60HzUs, 0.1);
}

TEST(StateStrobeTiming, OneLateStampBarelyMovesThePeriod) {
    // A single stamp 3 ms late (under the restart threshold) must not tilt the period estimate:
    // the phase window absorbs it, the long period baseline hardly notices.
    StrobeScheduler s = configured();
    feed_clean(s, 0, 600);
    s.on_frame(600, stamp(true_mid_us(600) + 3000));
    EXPECT_NEAR(s.period_us(), kPeriod60HzUs, 0.1);
}

TEST(StateStrobeTiming, DroppedFramesKeepTheLock) {
    StrobeScheduler s = configured();
    // Frames 10..14, 30 and 40..59 never arrive.
    for (std::uint64_t seq = 0; seq < 80; ++seq) {
        if ((seq >= 10 && seq < 15) || seq == 30 || (seq >= 40 && seq < 60)) continue;
        s.on_frame(seq, stamp(true_mid_us(seq)));
        if (seq >= 1) {
            EXPECT_TRUE(s.locked()) << seq;
        }
    }
    EXPECT_NEAR(s.period_us(), kPeriod60HzUs, 0.05);
    // Frames 80..82 are lost too: the prediction still lands on frame 83.
    const drivers::MonotonicUs now = delivered_after(82);
    const auto pulse = s.next_pulse(now);
    ASSERT_TRUE(pulse.has_value());
    EXPECT_EQ(pulse->for_sequence, 83U);
    EXPECT_NEAR(static_cast<double>(pulse->rise_us), ideal_rise_us(83), 1.0);
}

TEST(StateStrobeTiming, AGapInTheFirstTwoFramesStillLocksOnThePeriod) {
    StrobeScheduler s = configured();
    s.on_frame(0, stamp(true_mid_us(0)));
    s.on_frame(5, stamp(true_mid_us(5)));  // four dropped in between
    ASSERT_TRUE(s.locked());
    EXPECT_NEAR(s.period_us(), kPeriod60HzUs, 0.2);
}

TEST(StateStrobeTiming, StalledCameraRestartResetsTheFit) {
    StrobeScheduler s = configured();
    feed_clean(s, 0, 50);
    ASSERT_EQ(s.fitted_frames(), StrobeScheduler::kHistoryFrames);
    // The camera stalls for ~0.5 s and comes back with another phase, its sequence continuing.
    const double phase = 500'000.0 + 4'321.0 - 29 * kPeriod60HzUs;  // frame 50 arrives 0.5 s + 4.3 ms late
    s.on_frame(50, stamp(true_mid_us(50, phase)));
    EXPECT_EQ(s.fitted_frames(), 1U);
    EXPECT_FALSE(s.locked());
    EXPECT_FALSE(s.next_pulse(delivered_after(50, phase)).has_value());
    s.on_frame(51, stamp(true_mid_us(51, phase)));
    ASSERT_TRUE(s.locked());
    const auto early = s.next_pulse(delivered_after(51, phase));
    ASSERT_TRUE(early.has_value());
    EXPECT_EQ(early->for_sequence, 52U);
    EXPECT_NEAR(static_cast<double>(early->rise_us), ideal_rise_us(52, phase), 2.0);
    feed_clean(s, 52, 40, phase);
    const auto settled = s.next_pulse(delivered_after(91, phase));
    ASSERT_TRUE(settled.has_value());
    EXPECT_NEAR(static_cast<double>(settled->rise_us), ideal_rise_us(92, phase), 1.0);
}

TEST(StateStrobeTiming, SequenceRestartResetsTheFit) {
    StrobeScheduler s = configured();
    feed_clean(s, 100, 40);
    s.on_frame(0, stamp(true_mid_us(140)));  // a reopened camera counts from 0 again
    EXPECT_EQ(s.fitted_frames(), 1U);
    EXPECT_FALSE(s.locked());
}

TEST(StateStrobeTiming, SmallOffsetsAreNotTakenForARestart) {
    // 4000 us late is under a quarter period (4167 us): kept in the fit.
    StrobeScheduler kept = configured();
    feed_clean(kept, 0, 40);
    kept.on_frame(40, stamp(true_mid_us(40) + 4000));
    EXPECT_EQ(kept.fitted_frames(), StrobeScheduler::kHistoryFrames);
    EXPECT_TRUE(kept.locked());
    // 4300 us late is over it: a new fit starts from that frame.
    StrobeScheduler restarted = configured();
    feed_clean(restarted, 0, 40);
    restarted.on_frame(40, stamp(true_mid_us(40) + 4300));
    EXPECT_EQ(restarted.fitted_frames(), 1U);
    EXPECT_FALSE(restarted.locked());
}

TEST(StateStrobeTiming, RiseLeadsTheCentredPulseByTheLead) {
    for (const std::uint32_t lead : {0U, 50U, 200U}) {
        StrobeScheduler s;
        s.configure(16'667, kExposureUs, kWidthUs, lead);
        feed_clean(s, 0, 40);
        const auto pulse = s.next_pulse(delivered_after(39));
        ASSERT_TRUE(pulse.has_value());
        const double start = true_mid_us(40) - kExposureUs / 2.0;
        const double centred = start + (kExposureUs - kWidthUs) / 2.0;
        EXPECT_NEAR(centred - static_cast<double>(pulse->rise_us), static_cast<double>(lead), 1.0) << lead;
        // The pulse the controller fires (width W from the rise) ends inside the exposure.
        EXPECT_LE(static_cast<double>(pulse->rise_us) + kWidthUs, start + kExposureUs);
        EXPECT_GE(static_cast<double>(pulse->rise_us), start - lead - 1.0);
    }
}

TEST(StateStrobeTiming, NextPulseIsStrictlyAfterNow) {
    StrobeScheduler s = configured();
    feed_clean(s, 0, 40);
    const auto pulse = s.next_pulse(delivered_after(39));
    ASSERT_TRUE(pulse.has_value());
    const auto same = s.next_pulse(pulse->rise_us - 1);
    ASSERT_TRUE(same.has_value());
    EXPECT_EQ(same->for_sequence, pulse->for_sequence);
    EXPECT_EQ(same->rise_us, pulse->rise_us);
    const auto after = s.next_pulse(pulse->rise_us);
    ASSERT_TRUE(after.has_value());
    EXPECT_EQ(after->for_sequence, pulse->for_sequence + 1);
    EXPECT_GT(after->rise_us, pulse->rise_us);
    // Far in the future (a long-running fit): still the right frame.
    const auto later = s.next_pulse(stamp(true_mid_us(1000)));
    ASSERT_TRUE(later.has_value());
    EXPECT_EQ(later->for_sequence, 1001U);
}

TEST(StateStrobeTiming, FallIsAtLeastTheMinimumHighTime) {
    StrobeScheduler s;
    s.configure(16'667, kExposureUs, 20, kLeadUs);  // a 20 us pulse: the line still stays high 100 us
    feed_clean(s, 0, 40);
    const auto narrow = s.next_pulse(delivered_after(39));
    ASSERT_TRUE(narrow.has_value());
    EXPECT_EQ(narrow->fall_us - narrow->rise_us, StrobeScheduler::kMinHighUs);

    s.configure(16'667, kExposureUs, kWidthUs, kLeadUs);
    feed_clean(s, 0, 40);
    const auto wide = s.next_pulse(delivered_after(39));
    ASSERT_TRUE(wide.has_value());
    EXPECT_EQ(wide->fall_us - wide->rise_us, kWidthUs);
}

TEST(StateStrobeTiming, FallIsAlwaysBeforeTheNextRise) {
    StrobeScheduler s;
    s.configure(16'667, 16'667, 16'667, kLeadUs);  // a pulse as long as the frame
    feed_clean(s, 0, 40);
    const auto first = s.next_pulse(delivered_after(39));
    ASSERT_TRUE(first.has_value());
    const auto second = s.next_pulse(first->rise_us);
    ASSERT_TRUE(second.has_value());
    EXPECT_GT(first->fall_us, first->rise_us);
    EXPECT_LT(first->fall_us, second->rise_us);
    EXPECT_GE(second->rise_us - first->fall_us, StrobeScheduler::kMinLowUs);
}

TEST(StateStrobeTiming, WidthIsClampedToTheExposure) {
    StrobeScheduler s;
    s.configure(16'667, 2'000, 5'000, 0);  // W > E: treated as W = E, pulse starts at the exposure start
    feed_clean(s, 0, 40);
    const auto pulse = s.next_pulse(delivered_after(39));
    ASSERT_TRUE(pulse.has_value());
    EXPECT_NEAR(static_cast<double>(pulse->rise_us), true_mid_us(40) - 1'000.0, 1.0);
    EXPECT_EQ(pulse->fall_us - pulse->rise_us, 2'000U);
}

TEST(StateStrobeTiming, ResetAndReconfigureForgetThePhase) {
    StrobeScheduler s = configured();
    feed_clean(s, 0, 10);
    ASSERT_TRUE(s.locked());
    s.reset();
    EXPECT_FALSE(s.locked());
    EXPECT_FALSE(s.next_pulse(delivered_after(9)).has_value());
    feed_clean(s, 10, 5);
    s.configure(33'333, kExposureUs, kWidthUs);
    EXPECT_FALSE(s.locked());
    EXPECT_DOUBLE_EQ(s.period_us(), 33'333.0);
}

}  // namespace
}  // namespace emask::firmware::daemon
