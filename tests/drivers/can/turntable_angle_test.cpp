// Angle interpolation accuracy, end to end: the scripted drive follows a
// known position function of time and reports it (rounded to counts) in
// TPDO1 at each SYNC; the master's angle_at() at random times between the
// samples is compared with that function.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <random>

#include "turntable_sim.hpp"

namespace emask::drivers::testing {
namespace {

constexpr double kCpt = 1 << 20;
constexpr double kCountDeg = 360.0 / kCpt;  // one count: 0.000343 deg

struct Motion {
    double start_deg = 0;
    double velocity_deg_per_s = 30;
    double ripple_deg_per_s = 0;  // velocity ripple amplitude
    double ripple_hz = 1.5;
    MonotonicUs t0_us = 1'000'000;

    double deg(MonotonicUs t) const {
        const double s = static_cast<double>(t - t0_us) / 1e6;
        const double w = 2 * std::numbers::pi * ripple_hz;
        return start_deg + velocity_deg_per_s * s + (ripple_deg_per_s / w) * (1 - std::cos(w * s));
    }
};

struct Errors {
    double min_deg = 1e9;
    double max_deg = -1e9;
    double max_abs() const { return std::max(std::fabs(min_deg), std::fabs(max_deg)); }
    int queries = 0;
    int wrapped_checked = 0;
    bool crossed_360 = false;
};

struct AngleRun {
    PeerOptions peer;
    TurntableConfig config = fast_config();
    Motion motion;
    MonotonicUs latency_us = 0;  // SYNC on the wire: send -> drive
    MonotonicUs run_us = 1'500'000;
    bool echo = true;
};

Errors measure(const AngleRun& run, Sim** keep = nullptr) {
    static std::unique_ptr<Sim> last;
    last = std::make_unique<Sim>(run.peer, run.config);
    Sim& sim = *last;
    if (keep) *keep = &sim;
    sim.net.set_logging(false);
    sim.net.set_latency_us(run.latency_us);
    const Motion m = run.motion;
    sim.peer.set_motion_script([m](MonotonicUs t) { return m.deg(t) / kCountDeg; });
    if (run.echo) {
        EXPECT_TRUE(sim.bring_up());
    } else {
        EXPECT_TRUE(sim.table->start());
        EXPECT_TRUE(sim.bus->set_receive_own(false));  // after start(), which turns it on
        EXPECT_TRUE(sim.run_until([&] { return sim.st().phase == TurntablePhase::kRunning; }, 3'000'000));
    }
    sim.run_for(run.run_us);

    Errors e;
    const AngleHistory& h = sim.table->master().history();
    EXPECT_GE(h.size(), 30U);
    if (h.size() < 2) return e;
    std::mt19937_64 rng(42);
    std::uniform_int_distribution<MonotonicUs> pick(h.oldest_us(), h.newest_us());
    for (int i = 0; i < 3000; ++i) {
        const MonotonicUs t = pick(rng);
        const AngleAt a = sim.table->angle_at(t);
        EXPECT_TRUE(a.ok()) << to_string(a.error) << " at " << t;
        if (!a.ok()) continue;
        // The truth is defined at the time the drive sampled: the SYNC's
        // arrival, `latency_us` after our send.
        const double truth = m.deg(t);
        const double err = a.angle_deg - truth;
        e.min_deg = std::min(e.min_deg, err);
        e.max_deg = std::max(e.max_deg, err);
        ++e.queries;
        double wrapped_truth = std::fmod(truth, 360.0);
        if (wrapped_truth < 0) wrapped_truth += 360.0;
        double d = a.wrapped_deg - wrapped_truth;
        d -= 360.0 * std::round(d / 360.0);  // circular difference
        EXPECT_LE(std::fabs(d), std::fabs(err) + 1e-9);
        EXPECT_GE(a.wrapped_deg, 0.0);
        EXPECT_LT(a.wrapped_deg, 360.0);
        ++e.wrapped_checked;
        if (truth > 360.0) e.crossed_360 = true;
    }
    return e;
}

void report(const char* name, const Errors& e) {
    std::printf("[ accuracy ] %-44s error %+.6f .. %+.6f deg (%.2f counts) over %d queries\n", name,
                e.min_deg, e.max_deg, e.max_abs() / kCountDeg, e.queries);
    ::testing::Test::RecordProperty(std::string(name) + "_max_abs_mdeg", static_cast<int>(e.max_abs() * 1e6));
}

void expect_within(const Errors& e, double bound_deg) {
    EXPECT_GE(e.min_deg, -bound_deg);
    EXPECT_LE(e.max_deg, bound_deg);
    EXPECT_GT(e.queries, 2500);
}

TEST(TurntableAngleTest, ConstantVelocityWithinOneCount) {
    AngleRun run;
    run.latency_us = 130;  // SYNC arrives 130 us after we send it: the echo tells us
    const Errors e = measure(run);
    report("constant 30 deg/s, linear", e);
    expect_within(e, 1.0 * kCountDeg);
}

TEST(TurntableAngleTest, RippledVelocityLinearAndCubic) {
    AngleRun run;
    run.motion.ripple_deg_per_s = 6;  // 30 +- 6 deg/s at 1.5 Hz: 57 deg/s^2 peak
    run.latency_us = 130;
    const Errors lin = measure(run);
    report("rippled 30+-6 deg/s, linear", lin);
    // Chord error h^2/8 * a = (10 ms)^2 / 8 * 57 deg/s^2 = 0.0007 deg, plus rounding.
    expect_within(lin, 0.0007 + 1.0 * kCountDeg);
    EXPECT_GT(lin.max_abs(), 0.0003);  // the ripple is visible to a straight line

    run.config.interpolation = AngleInterpolation::kCubic;
    const Errors cub = measure(run);
    report("rippled 30+-6 deg/s, cubic", cub);
    expect_within(cub, 1.0 * kCountDeg);
    EXPECT_LT(cub.max_abs(), lin.max_abs());
}

TEST(TurntableAngleTest, WrapsAcross360) {
    AngleRun run;
    run.motion.start_deg = 350;  // past 360 after 1/3 s
    const Errors e = measure(run);
    report("across 360 deg", e);
    expect_within(e, 1.0 * kCountDeg);
    EXPECT_TRUE(e.crossed_360);
    EXPECT_EQ(e.wrapped_checked, e.queries);
}

TEST(TurntableAngleTest, WrapsAcrossThe32BitCounter) {
    AngleRun run;
    // INT32_MAX counts is 737280 deg; start 0.4 s (12 deg) short of it.
    run.motion.start_deg = 2147483647.0 * kCountDeg - 12.0;
    Sim* sim = nullptr;
    const Errors e = measure(run, &sim);
    report("across the 32-bit counter", e);
    expect_within(e, 1.0 * kCountDeg);
    ASSERT_NE(sim, nullptr);
    EXPECT_LT(sim->st().position_counts, 0);      // the raw counter wrapped ...
    EXPECT_GT(sim->st().position_deg, 737280.0);  // ... the unwrapped angle did not
    EXPECT_GE(sim->st().position_wrapped_deg, 0.0);
    EXPECT_LT(sim->st().position_wrapped_deg, 360.0);
}

TEST(TurntableAngleTest, DriveWithPerTurnPosition) {
    AngleRun run;
    run.peer.position_wraps_per_turn = true;
    run.config.position_wraps_per_turn = true;
    run.motion.start_deg = 20;
    run.motion.velocity_deg_per_s = -40;  // backwards through 0: the counter jumps to cpt - 1
    const Errors e = measure(run);
    report("per-turn counter, backwards through 0", e);
    expect_within(e, 1.0 * kCountDeg);
}

TEST(TurntableAngleTest, SyncStampBeatsReceiveStamp) {
    AngleRun run;
    run.peer.tpdo_delay_us = 300;
    run.peer.tpdo_jitter_us = 1000;  // the drive answers 0.3 .. 1.3 ms after SYNC
    const Errors sync = measure(run);
    report("jittery drive, SYNC stamps", sync);
    expect_within(sync, 1.0 * kCountDeg);

    run.config.sample_timestamp = SampleTimestamp::kReceive;
    run.config.receive_latency_us = 800;  // the mean, as a careful integrator would calibrate
    const Errors rx = measure(run);
    report("jittery drive, receive stamps", rx);
    // +-0.5 ms of jitter at 30 deg/s is +-0.015 deg.
    EXPECT_GT(rx.max_abs(), 0.005);
    EXPECT_LT(rx.max_abs(), 0.025);
    EXPECT_GT(rx.max_abs(), 10 * sync.max_abs());
}

TEST(TurntableAngleTest, SyncEchoCorrectsForWireTime) {
    AngleRun run;
    run.latency_us = 200;  // our send call precedes the SYNC on the wire by 200 us
    run.echo = false;      // stamp with the send call instead of the echo
    const Errors e = measure(run);
    report("no echo, 200 us wire latency", e);
    // Each sample is stamped 200 us before the drive took it, so every
    // answer runs 200 us ahead: 30 deg/s * 200 us = +0.006 deg.
    EXPECT_GT(e.min_deg, 0.005);
    EXPECT_LT(e.max_deg, 0.007);
}

TEST(TurntableAngleTest, ExtrapolatesOnlyBrieflyAndRefusesOldTimes) {
    AngleRun run;
    run.config.history_capacity = 32;  // 0.32 s of samples
    run.run_us = 1'000'000;
    Sim* sim = nullptr;
    (void)measure(run, &sim);
    ASSERT_NE(sim, nullptr);
    const AngleHistory& h = sim->table->master().history();
    const MonotonicUs newest = h.newest_us();
    const AngleAt ahead = sim->table->angle_at(newest + 5'000);
    ASSERT_TRUE(ahead.ok());
    EXPECT_TRUE(ahead.extrapolated);
    EXPECT_NEAR(ahead.angle_deg, run.motion.deg(newest + 5'000), 2 * kCountDeg);
    EXPECT_NEAR(ahead.velocity_deg_per_s, 30.0, 0.05);
    EXPECT_EQ(sim->table->angle_at(newest + 20'001).error, AngleError::kTooNew);  // 2 SYNC periods
    EXPECT_EQ(sim->table->angle_at(h.oldest_us() - 1).error, AngleError::kTooOld);
    EXPECT_LE(sim->now() - h.oldest_us(), 340'000U);
}

}  // namespace
}  // namespace emask::drivers::testing
