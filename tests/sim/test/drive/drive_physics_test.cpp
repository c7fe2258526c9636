// Physical bounds of the virtual drive, seen through the world's truth and
// the encoder: the acceleration limit, ripple amplitude, stutter, encoder
// quantisation, option validation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "drive_test_support.hpp"

namespace emask::sim::testing {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

// PV spin at deg_per_s with a steep profile (the torque limit decides).
void spin(DriveHarness& h, double deg_per_s) {
    h.bring_up_with_emask_mapping();
    ASSERT_EQ(h.sdo_write(0x6060, 0, 3, 1), co::SdoAbortCode::kNone);
    ASSERT_EQ(h.sdo_write(0x6083, 0, static_cast<std::uint32_t>(5000 * counts_per_deg()), 4),
              co::SdoAbortCode::kNone);
    h.enable();
    h.cycle(10'000, 0x0F, static_cast<std::int32_t>(deg_per_s * counts_per_deg()), false);
}

TEST(VirtualDrivePhysics, AccelerationNeverExceedsTheLimit) {
    auto o = DriveHarness::quiet_options();
    o.max_accel_deg_per_s2 = 200;
    o.stutter_rate_per_s = 5;  // stutters are accelerations too
    o.ripple_pct = 5;
    DriveHarness h(o);
    spin(h, 90);
    double prev_v = h.world.turntable.latest().velocity_rad_per_s;
    drivers::MonotonicUs prev_t = h.world.turntable.latest().t_us;
    double max_accel = 0;
    const auto v = static_cast<std::int32_t>(90 * counts_per_deg());
    for (int i = 0; i < 200; ++i) {  // 2 s
        h.cycle(10'000, 0x0F, v, false);
        const auto s = h.world.turntable.latest();
        const double a =
            std::fabs(s.velocity_rad_per_s - prev_v) / (static_cast<double>(s.t_us - prev_t) * 1e-6);
        max_accel = std::max(max_accel, a * kRadToDeg);
        prev_v = s.velocity_rad_per_s;
        prev_t = s.t_us;
    }
    EXPECT_LE(max_accel, 200.0 * (1 + 1e-9));
    EXPECT_GE(max_accel, 150.0);  // the limit was actually approached (spin-up from 0)
}

TEST(VirtualDrivePhysics, RippleStaysWithinItsAmplitude) {
    auto o = DriveHarness::quiet_options();
    o.ripple_pct = 4;
    o.ripple_cycles_per_turn = 6;
    DriveHarness h(o);
    spin(h, 72);
    const auto v = static_cast<std::int32_t>(72 * counts_per_deg());
    h.cycle(500'000, 0x0F, v, false);  // settled
    double lo = 1e9, hi = -1e9;
    for (int i = 0; i < 500; ++i) {  // 5 s: one full turn, six ripple periods
        h.cycle(10'000, 0x0F, v, false);
        const double ratio = h.drive->velocity_deg_per_s() / 72.0;
        lo = std::min(lo, ratio);
        hi = std::max(hi, ratio);
    }
    EXPECT_GE(lo, 0.96 - 1e-6);
    EXPECT_LE(hi, 1.04 + 1e-6);
    EXPECT_LT(lo, 0.965);  // and the ripple is really there
    EXPECT_GT(hi, 1.035);
}

TEST(VirtualDrivePhysics, StutterSlowsDownBriefly) {
    auto o = DriveHarness::quiet_options();
    o.stutter_rate_per_s = 2;
    o.stutter_depth_pct = 40;
    DriveHarness h(o);
    spin(h, 36);
    const auto v = static_cast<std::int32_t>(36 * counts_per_deg());
    h.cycle(1'000'000, 0x0F, v, false);  // past the spin-up
    double lo = 1e9, hi = -1e9;
    for (int i = 0; i < 5000; ++i) {  // 5 s in 1 ms steps
        if (i % 10 == 0) h.sync();
        if (i % 10 == 1) h.rpdo1(0x0F, v);
        h.run_us(1'000);
        lo = std::min(lo, h.drive->velocity_deg_per_s());
        hi = std::max(hi, h.drive->velocity_deg_per_s());
    }
    EXPECT_LT(lo, 36 * (1 - 0.2 * 0.5));  // at least one event at >= half the depth, through the lag
    EXPECT_GE(lo, 36 * (1 - 0.4) - 1e-6);
    EXPECT_LE(hi, 36 + 1e-6);  // a stutter only slows down
}

TEST(VirtualDrivePhysics, EncoderQuantisesTheTrueAngle) {
    auto o = DriveHarness::quiet_options();
    o.initial_angle_deg = 12.3456;
    o.truth_period_us = 100;  // a truth sample at every step of this harness
    DriveHarness h(o);
    spin(h, 7);
    const auto v = static_cast<std::int32_t>(7 * counts_per_deg());
    int fractional = 0;
    for (int i = 0; i < 100; ++i) {
        h.cycle(10'000, 0x0F, v, false);
        const double exact = h.drive->angle_deg() * counts_per_deg() - h.drive->encoder_offset_counts();
        const std::int32_t reported = h.drive->position_actual_counts();
        EXPECT_LE(static_cast<double>(reported), exact);
        EXPECT_GT(static_cast<double>(reported) + 1.0, exact);
        if (exact - std::floor(exact) > 0.01) ++fractional;
        const double truth_deg = h.world.turntable.angle_at_rad(h.now_us) * kRadToDeg;
        EXPECT_NEAR(truth_deg, h.drive->angle_deg(), 1e-6);
    }
    EXPECT_GT(fractional, 50);  // the true angle really has sub-count parts
}

TEST(VirtualDrivePhysics, OptionsAreValidatedByName) {
    World world(1);
    VirtualDriveOptions o;
    o.node_id = 0;
    auto d = VirtualDrive::create(world, o);
    ASSERT_FALSE(d.has_value());
    EXPECT_NE(d.status().message().find("drive.node_id = 0"), std::string::npos) << d.status().message();
    o = VirtualDriveOptions{};
    o.ripple_pct = 60;
    d = VirtualDrive::create(world, o);
    ASSERT_FALSE(d.has_value());
    EXPECT_NE(d.status().message().find("drive.ripple_pct"), std::string::npos);
    o = VirtualDriveOptions{};
    o.home_switch_width_deg = 0;
    EXPECT_FALSE(VirtualDrive::create(world, o).has_value());
    EXPECT_TRUE(VirtualDrive::create(world, VirtualDriveOptions{}).has_value());
}

}  // namespace
}  // namespace emask::sim::testing
