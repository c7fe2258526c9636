#include "emask/sim/world.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace emask::sim {
namespace {

TEST(TurntableTruth, InterpolatesBetweenSamplesAndExtrapolatesWithVelocity) {
    TurntableTruth t;
    EXPECT_DOUBLE_EQ(t.angle_at_rad(123), 0.0);  // nothing published yet
    t.publish({1000, 1.0, 2.0});
    t.publish({2000, 3.0, 2.0});
    t.publish({1500, 9.0, 0.0});  // out of order: ignored
    EXPECT_DOUBLE_EQ(t.angle_at_rad(500), 1.0);
    EXPECT_DOUBLE_EQ(t.angle_at_rad(1000), 1.0);
    EXPECT_DOUBLE_EQ(t.angle_at_rad(1250), 1.5);
    EXPECT_DOUBLE_EQ(t.angle_at_rad(2000), 3.0);
    EXPECT_NEAR(t.angle_at_rad(2500), 3.0 + 2.0 * 0.0005, 1e-12);
    EXPECT_EQ(t.latest().t_us, 2000U);
}

TEST(TurntableTruth, KeepsOnlyTheNewestSamplesWhenFull) {
    TurntableTruth t;
    for (MonotonicUs i = 0; i < 20000; ++i) t.publish({i * 1000, static_cast<double>(i), 1000.0});
    // Sample 0..3615 fell out: before the oldest kept sample the angle is clamped to it.
    EXPECT_DOUBLE_EQ(t.angle_at_rad(0), 20000.0 - 16384.0);
    EXPECT_DOUBLE_EQ(t.angle_at_rad(19000 * 1000 + 500), 19000.5);
}

TEST(GpioWorld, RecordsEdgesAndAnswersLevelsInThePast) {
    GpioWorld g;
    int calls = 0;
    g.add_listener([&](SimLine line, bool level, MonotonicUs t) {
        EXPECT_EQ(line, SimLine::kStrobe);
        EXPECT_GT(t, 0U);
        (void)level;
        ++calls;
    });
    g.set_level(SimLine::kStrobe, true, 100);
    g.set_level(SimLine::kStrobe, true, 150);  // unchanged: no edge
    g.set_level(SimLine::kStrobe, false, 200);
    g.set_level(SimLine::kStrobe, true, 400);
    EXPECT_EQ(calls, 3);
    EXPECT_FALSE(g.level_at(SimLine::kStrobe, 99));
    EXPECT_TRUE(g.level_at(SimLine::kStrobe, 100));
    EXPECT_TRUE(g.level_at(SimLine::kStrobe, 199));
    EXPECT_FALSE(g.level_at(SimLine::kStrobe, 300));
    EXPECT_TRUE(g.level(SimLine::kStrobe));
    EXPECT_EQ(g.rising_edges(SimLine::kStrobe, 0, 1000), (std::vector<MonotonicUs>{100, 400}));
    EXPECT_EQ(g.rising_edges(SimLine::kStrobe, 101, 400), (std::vector<MonotonicUs>{}));
    // [0, 500): high 100..200 and 400..500 = 200 of 500.
    EXPECT_DOUBLE_EQ(g.high_fraction(SimLine::kStrobe, 0, 500), 0.4);
    EXPECT_DOUBLE_EQ(g.high_fraction(SimLine::kStrobe, 150, 250), 0.5);
    EXPECT_DOUBLE_EQ(g.high_fraction(SimLine::kStrobe, 500, 500), 0.0);
    EXPECT_FALSE(g.level(SimLine::kLightEnable));
}

TEST(GpioWorld, OldHistoryFoldsIntoTheInitialLevel) {
    GpioWorld g;
    for (MonotonicUs i = 1; i <= 5001; ++i) g.set_level(SimLine::kStatusLed, (i % 2) == 1, i * 10);
    // 5001 edges, 4096 kept: edge 905 (level high, odd) is the oldest kept.
    EXPECT_TRUE(g.level_at(SimLine::kStatusLed, 0));  // initial level = the level before edge 906
    EXPECT_TRUE(g.level_at(SimLine::kStatusLed, 50010));
}

void light_up(World& w, StrobeMode mode, std::uint32_t width_us) {
    LightChannelTruth c;
    c.enabled = true;
    c.output_on = true;
    c.intensity_permille = 500;
    c.strobe_mode = mode;
    c.strobe_width_us = width_us;
    w.light.set(LightChannel::kCoax, c);
    w.gpio.set_level(SimLine::kLightEnable, true, 10);
}

TEST(WorldLight, ContinuousLightNeedsItsPowerLine) {
    World w(1);
    light_up(w, StrobeMode::kContinuous, 0);
    EXPECT_DOUBLE_EQ(w.light_exposure(LightChannel::kCoax, 1000, 2000), 0.5);
    EXPECT_DOUBLE_EQ(w.light_exposure(LightChannel::kPhoto, 1000, 2000), 0.0);  // channel off
    w.gpio.set_level(SimLine::kLightEnable, false, 3000);
    EXPECT_DOUBLE_EQ(w.light_exposure(LightChannel::kCoax, 3000, 4000), 0.0);
    // The line projector hangs on projector_enable, not light_enable.
    LightChannelTruth line = w.light.get(LightChannel::kCoax);
    w.light.set(LightChannel::kLine, line);
    EXPECT_DOUBLE_EQ(w.light_exposure(LightChannel::kLine, 3000, 4000), 0.0);
    w.gpio.set_level(SimLine::kProjectorEnable, true, 5000);
    EXPECT_DOUBLE_EQ(w.light_exposure(LightChannel::kLine, 5000, 6000), 0.5);
}

TEST(WorldLight, TriggeredPulseCountsOnlyTheOverlapWithTheExposure) {
    World w(1);
    light_up(w, StrobeMode::kTriggeredPulse, 200);
    w.gpio.set_level(SimLine::kStrobe, true, 900);  // pulse 900..1100
    w.gpio.set_level(SimLine::kStrobe, false, 950);
    // Exposure 1000..2000: 100 us of the pulse fall inside.
    EXPECT_NEAR(w.light_exposure(LightChannel::kCoax, 1000, 2000), 0.5 * 0.1, 1e-12);
    // Exposure 1200..2000: none.
    EXPECT_DOUBLE_EQ(w.light_exposure(LightChannel::kCoax, 1200, 2000), 0.0);
    // Two overlapping triggers do not light twice.
    w.gpio.set_level(SimLine::kStrobe, true, 3000);
    w.gpio.set_level(SimLine::kStrobe, false, 3010);
    w.gpio.set_level(SimLine::kStrobe, true, 3100);
    w.gpio.set_level(SimLine::kStrobe, false, 3110);
    EXPECT_NEAR(w.light_exposure(LightChannel::kCoax, 3000, 4000), 0.5 * 0.3, 1e-12);
    // Without output_on (e.g. watchdog shutdown) nothing.
    LightChannelTruth c = w.light.get(LightChannel::kCoax);
    c.output_on = false;
    w.light.set(LightChannel::kCoax, c);
    EXPECT_DOUBLE_EQ(w.light_exposure(LightChannel::kCoax, 1000, 2000), 0.0);
}

TEST(WorldLight, GatedFollowsTheStrobeLine) {
    World w(1);
    light_up(w, StrobeMode::kGated, 0);
    w.gpio.set_level(SimLine::kStrobe, true, 1250);
    w.gpio.set_level(SimLine::kStrobe, false, 1500);
    EXPECT_NEAR(w.light_exposure(LightChannel::kCoax, 1000, 2000), 0.5 * 0.25, 1e-12);
}

TEST(World, DerivedSeedsDifferPerComponentAndPerRunSeed) {
    World a(1);
    World b(2);
    EXPECT_NE(a.derive_seed("drive"), a.derive_seed("camera"));
    EXPECT_NE(a.derive_seed("drive"), b.derive_seed("drive"));
    EXPECT_EQ(a.derive_seed("drive"), World(1).derive_seed("drive"));
}

TEST(World, ButtonPressIsReleasedByTheTimer) {
    World w(1);
    ASSERT_TRUE(apply_fault(w, "gpio.button", std::vector<std::string>{"press"}));
    EXPECT_TRUE(w.gpio.level(SimLine::kStartButton));
    const auto due = w.faults.button_release_at_us.load();
    w.run_timers(due - 1);
    EXPECT_TRUE(w.gpio.level(SimLine::kStartButton));
    w.run_timers(due);
    EXPECT_FALSE(w.gpio.level(SimLine::kStartButton));
    EXPECT_EQ(w.faults.button_release_at_us.load(), 0U);
}

TEST(SimLines, NamesAreTheBoardFileNames) {
    EXPECT_STREQ(line_name(SimLine::kEstop), "ESTOP");
    EXPECT_STREQ(line_name(SimLine::kProjectorEnable), "PROJECTOR_ENABLE");
    EXPECT_TRUE(is_firmware_input(SimLine::kStartButton));
    EXPECT_FALSE(is_firmware_input(SimLine::kStrobe));
}

}  // namespace
}  // namespace emask::sim
