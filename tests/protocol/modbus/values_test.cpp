// Value codecs: permille, the two-register u32 (high word first), strobe mode
// and width, watchdog timeout, temperature (0.1 degC), fault bits, firmware
// version. Both bounds of every range.
#include <gtest/gtest.h>

#include <random>

#include "emask/protocol/modbus/values.hpp"
#include "test_util.hpp"

namespace emask::protocol::modbus {
namespace {

using test::fails_with;

TEST(modbus_Values, Permille) {
    EXPECT_EQ(*check_permille(0, "x"), 0);
    EXPECT_EQ(*check_permille(1000, "x"), 1000);
    EXPECT_TRUE(fails_with(check_permille(1001, "photo.intensity_permille", 7), ErrorCode::kFieldOutOfRange,
                           "photo.intensity_permille"));
    EXPECT_EQ(check_permille(1001, "photo.intensity_permille", 7).error().offset, 7U);
    EXPECT_FALSE(check_permille(0xFFFFFFFFU, "x").ok());
}

TEST(modbus_Values, U32HighWordFirst) {
    EXPECT_EQ(split_u32(200), (std::array<std::uint16_t, 2>{0x0000, 0x00C8}));
    EXPECT_EQ(split_u32(1'000'000), (std::array<std::uint16_t, 2>{0x000F, 0x4240}));
    EXPECT_EQ(split_u32(0x12345678), (std::array<std::uint16_t, 2>{0x1234, 0x5678}));
    EXPECT_EQ(join_u32(0x000F, 0x4240), 1'000'000U);
    EXPECT_EQ(join_u32(0xFFFF, 0xFFFF), 0xFFFFFFFFU);
    std::mt19937 rng(32);
    for (int i = 0; i < 10000; ++i) {
        const std::uint32_t v = rng();
        const auto w = split_u32(v);
        EXPECT_EQ(join_u32(w[0], w[1]), v);
    }
}

TEST(modbus_Values, StrobeModeAndWidth) {
    EXPECT_EQ(*decode_strobe_mode(0, "m"), StrobeMode::kContinuous);
    EXPECT_EQ(*decode_strobe_mode(1, "m"), StrobeMode::kTriggeredPulse);
    EXPECT_EQ(*decode_strobe_mode(2, "m"), StrobeMode::kGated);
    EXPECT_TRUE(fails_with(decode_strobe_mode(3, "line.strobe_mode"), ErrorCode::kFieldOutOfRange,
                           "line.strobe_mode"));
    EXPECT_FALSE(decode_strobe_mode(0xFFFF, "m").ok());
    EXPECT_STREQ(to_string(StrobeMode::kTriggeredPulse), "triggered-pulse");
    EXPECT_TRUE(fails_with(check_strobe_width_us(0, "w"), ErrorCode::kFieldOutOfRange, "w"));
    EXPECT_EQ(*check_strobe_width_us(1, "w"), 1U);
    EXPECT_EQ(*check_strobe_width_us(1'000'000, "w"), 1'000'000U);
    EXPECT_TRUE(fails_with(check_strobe_width_us(1'000'001, "w"), ErrorCode::kFieldOutOfRange, "w"));
}

TEST(modbus_Values, WatchdogTimeout) {
    EXPECT_EQ(*check_watchdog_timeout_ms(0, "t"), 0);
    EXPECT_TRUE(fails_with(check_watchdog_timeout_ms(1, "t"), ErrorCode::kFieldOutOfRange, "t"));
    EXPECT_TRUE(fails_with(check_watchdog_timeout_ms(9, "t"), ErrorCode::kFieldOutOfRange, "t"));
    EXPECT_EQ(*check_watchdog_timeout_ms(10, "t"), 10);
    EXPECT_EQ(*check_watchdog_timeout_ms(60000, "t"), 60000);
    EXPECT_TRUE(fails_with(check_watchdog_timeout_ms(60001, "t"), ErrorCode::kFieldOutOfRange, "t"));
}

TEST(modbus_Values, TemperatureTenthsOfADegree) {
    EXPECT_EQ(*decode_temperature_0p1c(0x00FA, "t"), 250);   // 25.0 degC
    EXPECT_EQ(*decode_temperature_0p1c(0xFF9C, "t"), -100);  // -10.0 degC
    EXPECT_EQ(*decode_temperature_0p1c(0xFDDA, "t"), -550);  // lower bound
    EXPECT_TRUE(fails_with(decode_temperature_0p1c(0xFDD9, "coax.temperature_0p1c"),
                           ErrorCode::kFieldOutOfRange, "coax.temperature_0p1c"));
    EXPECT_EQ(*decode_temperature_0p1c(0x05DC, "t"), 1500);  // upper bound
    EXPECT_FALSE(decode_temperature_0p1c(0x05DD, "t").ok());
    EXPECT_FALSE(decode_temperature_0p1c(0x8000, "t").ok()) << "sensor missing";
    EXPECT_FALSE(decode_temperature_0p1c(0x7FFF, "t").ok());
    EXPECT_EQ(*encode_temperature_0p1c(-100, "t"), 0xFF9C);
    EXPECT_EQ(*encode_temperature_0p1c(1500, "t"), 0x05DC);
    EXPECT_FALSE(encode_temperature_0p1c(1501, "t").ok());
    EXPECT_FALSE(encode_temperature_0p1c(-551, "t").ok());
    EXPECT_DOUBLE_EQ(temperature_0p1c_to_celsius(-100), -10.0);
    EXPECT_DOUBLE_EQ(temperature_0p1c_to_celsius(255), 25.5);
    for (int t = -550; t <= 1500; ++t) {
        const auto v = static_cast<std::int16_t>(t);
        EXPECT_EQ(*decode_temperature_0p1c(*encode_temperature_0p1c(v, "t"), "t"), v);
    }
}

TEST(modbus_Values, FaultBits) {
    const ChannelFaults f = decode_channel_faults(0x0005);
    EXPECT_TRUE(f.over_temperature);
    EXPECT_FALSE(f.led_open);
    EXPECT_TRUE(f.led_short);
    EXPECT_FALSE(f.over_current);
    EXPECT_EQ(f.unknown_bits, 0);
    EXPECT_TRUE(f.any());
    EXPECT_FALSE(decode_channel_faults(0).any());
    const ChannelFaults future = decode_channel_faults(0x8002);
    EXPECT_TRUE(future.led_open);
    EXPECT_EQ(future.unknown_bits, 0x8000);
    EXPECT_TRUE(decode_channel_faults(0x0010).any()) << "an unknown bit counts as a fault";
    EXPECT_TRUE(decode_channel_faults(0x0008).over_current);

    const DeviceFaults d = decode_device_faults(0x0002);
    EXPECT_TRUE(d.watchdog_expired);
    EXPECT_FALSE(d.supply_under_voltage);
    EXPECT_TRUE(decode_device_faults(0x0001).supply_under_voltage);
    EXPECT_TRUE(decode_device_faults(0x0004).supply_over_voltage);
    EXPECT_TRUE(decode_device_faults(0x0008).config_invalid);
    EXPECT_EQ(decode_device_faults(0x0100).unknown_bits, 0x0100);
    EXPECT_FALSE(decode_device_faults(0).any());
    for (std::uint32_t reg = 0; reg <= 0xFFFF; ++reg) {
        const auto r = static_cast<std::uint16_t>(reg);
        ASSERT_EQ(encode_channel_faults(decode_channel_faults(r)), r);
        ASSERT_EQ(encode_device_faults(decode_device_faults(r)), r);
    }
}

TEST(modbus_Values, FirmwareVersion) {
    EXPECT_EQ(decode_firmware_version(0x0102), (FirmwareVersion{1, 2}));
    EXPECT_EQ(encode_firmware_version({2, 10}), 0x020A);
    EXPECT_EQ(decode_firmware_version(0xFFFF), (FirmwareVersion{255, 255}));
    EXPECT_EQ(kEmaskLightDeviceId, 0x4C43);
}

}  // namespace
}  // namespace emask::protocol::modbus
