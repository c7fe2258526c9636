// limit_light / limit_settings: board limits applied to every light setting.
#include <gtest/gtest.h>

#include <optional>

#include "daemon/state/light_limits.hpp"

namespace emask::firmware::daemon {
namespace {

namespace hid = protocol::hid;
namespace modbus = protocol::modbus;

BoardLimits test_limits() {
    BoardLimits limits;
    limits.max_intensity_permille = {600, 1000, 800};  // coax, photo, line
    limits.max_strobe_duty_permille = 250;
    return limits;
}

hid::SetLight coax(std::uint16_t intensity, hid::StrobeMode mode = hid::StrobeMode::kNone,
                   std::uint32_t width_us = 0) {
    hid::SetLight request;
    request.channel = hid::LightChannel::kCoax;
    request.enable = true;
    request.intensity_permille = intensity;
    request.strobe_mode = mode;
    request.strobe_width_us = width_us;
    return request;
}

TEST(StateLightLimits, ChannelsMapOneToOne) {
    EXPECT_EQ(to_modbus_channel(hid::LightChannel::kCoax), modbus::LightChannel::kCoax);
    EXPECT_EQ(to_modbus_channel(hid::LightChannel::kPhoto), modbus::LightChannel::kPhoto);
    EXPECT_EQ(to_modbus_channel(hid::LightChannel::kLine), modbus::LightChannel::kLine);
}

TEST(StateLightLimits, IntensityWithinTheLimitPassesUnchanged) {
    const LimitedLight out = limit_light(coax(600), test_limits(), std::nullopt, std::nullopt);
    EXPECT_FALSE(out.limited);
    EXPECT_EQ(out.note, "");
    EXPECT_TRUE(out.settings.enabled);
    EXPECT_EQ(out.settings.intensity_permille, 600);
    EXPECT_EQ(out.settings.strobe_mode, modbus::StrobeMode::kContinuous);
}

TEST(StateLightLimits, IntensityAboveTheChannelLimitIsClamped) {
    const LimitedLight out = limit_light(coax(900), test_limits(), std::nullopt, std::nullopt);
    EXPECT_TRUE(out.limited);
    EXPECT_EQ(out.settings.intensity_permille, 600);
    EXPECT_EQ(out.note, "coax intensity 900 -> 600 permille (limits.max_intensity_permille)");

    hid::SetLight line = coax(801);
    line.channel = hid::LightChannel::kLine;
    const LimitedLight line_out = limit_light(line, test_limits(), std::nullopt, std::nullopt);
    EXPECT_TRUE(line_out.limited);
    EXPECT_EQ(line_out.settings.intensity_permille, 800);

    hid::SetLight photo = coax(1000);
    photo.channel = hid::LightChannel::kPhoto;
    EXPECT_FALSE(limit_light(photo, test_limits(), std::nullopt, std::nullopt).limited);
}

TEST(StateLightLimits, StrobeModesMapToControllerModes) {
    const BoardLimits limits = test_limits();
    EXPECT_EQ(limit_light(coax(100, hid::StrobeMode::kNone), limits, {}, {}).settings.strobe_mode,
              modbus::StrobeMode::kContinuous);
    EXPECT_EQ(limit_light(coax(100, hid::StrobeMode::kStrobe, 50), limits, {}, {}).settings.strobe_mode,
              modbus::StrobeMode::kTriggeredPulse);
    EXPECT_EQ(limit_light(coax(100, hid::StrobeMode::kContinuous), limits, {}, {}).settings.strobe_mode,
              modbus::StrobeMode::kGated);
}

TEST(StateLightLimits, DutyGuardIsAlwaysTheBoardLimit) {
    const BoardLimits limits = test_limits();
    EXPECT_EQ(limit_light(coax(100), limits, {}, {}).settings.max_duty_permille, 250);
    modbus::ChannelSettings wanted;
    wanted.max_duty_permille = 1000;  // the daemon cannot loosen it either
    EXPECT_EQ(limit_settings(modbus::LightChannel::kPhoto, wanted, limits, {}, {}).settings.max_duty_permille,
              250);
}

TEST(StateLightLimits, NonPulseModesKeepAValidWidthRegister) {
    const LimitedLight out = limit_light(coax(100, hid::StrobeMode::kNone, 0), test_limits(), 16'667, 5'000);
    EXPECT_FALSE(out.limited);
    EXPECT_GE(out.settings.strobe_width_us, modbus::kStrobeWidthMinUs);
    EXPECT_LE(out.settings.strobe_width_us, modbus::kStrobeWidthMaxUs);
}

TEST(StateLightLimits, StrobeWidthWithinLimitsPassesUnchanged) {
    // 4000 us <= exposure 5000 us and <= 250 permille x 16667 us = 4166 us.
    const LimitedLight out =
        limit_light(coax(500, hid::StrobeMode::kStrobe, 4000), test_limits(), 16'667, 5'000);
    EXPECT_FALSE(out.limited);
    EXPECT_EQ(out.settings.strobe_width_us, 4000U);
}

TEST(StateLightLimits, StrobeWidthIsClampedToTheExposure) {
    const LimitedLight out =
        limit_light(coax(500, hid::StrobeMode::kStrobe, 3000), test_limits(), std::nullopt, 2'000);
    EXPECT_TRUE(out.limited);
    EXPECT_EQ(out.settings.strobe_width_us, 2000U);
    EXPECT_EQ(out.note, "coax strobe width 3000 -> 2000 us (exposure_us)");
}

TEST(StateLightLimits, StrobeWidthIsClampedToTheDutyLimit) {
    const LimitedLight at =
        limit_light(coax(500, hid::StrobeMode::kStrobe, 4166), test_limits(), 16'667, std::nullopt);
    EXPECT_FALSE(at.limited);
    const LimitedLight over =
        limit_light(coax(500, hid::StrobeMode::kStrobe, 4167), test_limits(), 16'667, std::nullopt);
    EXPECT_TRUE(over.limited);
    EXPECT_EQ(over.settings.strobe_width_us, 4166U);
    EXPECT_NE(over.note.find("limits.max_strobe_duty_permille 250"), std::string::npos) << over.note;
}

TEST(StateLightLimits, SeveralClampsAreAllNoted) {
    // Intensity, then exposure 10000 us, then duty 250 x 16667 = 4166 us.
    const LimitedLight out =
        limit_light(coax(1000, hid::StrobeMode::kStrobe, 12'000), test_limits(), 16'667, 10'000);
    EXPECT_TRUE(out.limited);
    EXPECT_EQ(out.settings.intensity_permille, 600);
    EXPECT_EQ(out.settings.strobe_width_us, 4166U);
    EXPECT_EQ(
        out.note,
        "coax intensity 1000 -> 600 permille (limits.max_intensity_permille); "
        "coax strobe width 12000 -> 10000 us (exposure_us); "
        "coax strobe width 10000 -> 4166 us (limits.max_strobe_duty_permille 250 x frame period 16667 us)");
}

TEST(StateLightLimits, ZeroStrobeWidthBecomesOneMicrosecond) {
    const LimitedLight out =
        limit_light(coax(100, hid::StrobeMode::kStrobe, 0), test_limits(), std::nullopt, std::nullopt);
    EXPECT_TRUE(out.limited);
    EXPECT_EQ(out.settings.strobe_width_us, 1U);
    EXPECT_EQ(out.note, "coax strobe width 0 -> 1 us (minimum)");
}

TEST(StateLightLimits, ZeroDutyLimitStillLeavesAValidPulse) {
    BoardLimits limits = test_limits();
    limits.max_strobe_duty_permille = 0;
    const LimitedLight out =
        limit_light(coax(100, hid::StrobeMode::kStrobe, 500), limits, 16'667, std::nullopt);
    EXPECT_TRUE(out.limited);
    EXPECT_EQ(out.settings.strobe_width_us, 1U);  // the controller's duty guard (0) stops it
    EXPECT_EQ(out.settings.max_duty_permille, 0);
}

TEST(StateLightLimits, GatedAboveTheDutyLimitIsNotedButNotChanged) {
    // 4166 / 16667 = 249.96 permille: within 250.
    const LimitedLight within =
        limit_light(coax(100, hid::StrobeMode::kContinuous), test_limits(), 16'667, 4'166);
    EXPECT_FALSE(within.limited);
    // 4200 / 16667 = 252 permille: over.
    const LimitedLight over =
        limit_light(coax(100, hid::StrobeMode::kContinuous), test_limits(), 16'667, 4'200);
    EXPECT_TRUE(over.limited);
    EXPECT_EQ(over.settings.strobe_mode, modbus::StrobeMode::kGated);
    EXPECT_EQ(over.settings.max_duty_permille, 250);
    EXPECT_NE(over.note.find("coax gated duty 251 > 250 permille"), std::string::npos) << over.note;
    // Without both timings there is nothing to compare.
    EXPECT_FALSE(
        limit_light(coax(100, hid::StrobeMode::kContinuous), test_limits(), std::nullopt, 15'000).limited);
}

TEST(StateLightLimits, DaemonSettingsGetTheSameLimits) {
    modbus::ChannelSettings wanted;
    wanted.enabled = true;
    wanted.intensity_permille = 2000;  // beyond even the register range
    wanted.strobe_mode = modbus::StrobeMode::kTriggeredPulse;
    wanted.strobe_width_us = 2'000'000;
    const LimitedLight out =
        limit_settings(modbus::LightChannel::kCoax, wanted, test_limits(), std::nullopt, 1'500);
    EXPECT_TRUE(out.limited);
    EXPECT_EQ(out.settings.intensity_permille, 600);
    EXPECT_EQ(out.settings.strobe_width_us, 1500U);
    EXPECT_TRUE(out.settings.enabled);

    modbus::ChannelSettings gated;
    gated.strobe_mode = modbus::StrobeMode::kGated;
    gated.strobe_width_us = 0;  // unused in gated mode: fixed silently
    const LimitedLight gated_out = limit_settings(modbus::LightChannel::kPhoto, gated, test_limits(), {}, {});
    EXPECT_FALSE(gated_out.limited);
    EXPECT_EQ(gated_out.settings.strobe_width_us, 1U);
}

TEST(StateLightLimits, DisabledLightIsStillKeptWithinLimits) {
    hid::SetLight off = coax(900);
    off.enable = false;
    const LimitedLight out = limit_light(off, test_limits(), std::nullopt, std::nullopt);
    EXPECT_FALSE(out.settings.enabled);
    EXPECT_EQ(out.settings.intensity_permille, 600);
    EXPECT_TRUE(out.limited);
}

}  // namespace
}  // namespace emask::firmware::daemon
