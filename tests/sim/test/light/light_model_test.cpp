// The light controller model on a synthetic clock: validation like the real
// device, the watchdog of docs/protocol-modbus.md §3, the thermal model of
// docs/sim/light.md §4. Expected numbers are worked out by hand from the
// documented first-order model, not by running it.
#include "light_model.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>

namespace emask::sim {
namespace {

namespace pm = protocol::modbus;
using pm::ModbusFunction;

constexpr MonotonicUs kT0 = 10'000'000;  // an arbitrary start on the monotonic clock
constexpr MonotonicUs ms(std::uint64_t v) { return v * 1000U; }

VirtualLightThermal fast_thermal() {
    VirtualLightThermal th;
    th.ambient_c = 25.0;
    th.full_power_rise_c = 60.0;
    th.time_constant_s = 1.0;
    th.trip_c = 80.0;
    th.clear_c = 70.0;
    th.step_ms = 10;
    return th;
}

struct LightModelTest : ::testing::Test {
    World world{1};
    LightModel model{pm::default_map(), fast_thermal(), pm::FirmwareVersion{1, 2}, kT0};

    std::uint8_t write_reg(std::uint16_t address, std::uint16_t value, MonotonicUs t) {
        model.advance(t, world.gpio, false);
        const std::array<std::uint16_t, 1> v{value};
        return model.write(ModbusFunction::kWriteSingleRegister, address, v, t);
    }
    std::uint8_t write_coil(std::uint16_t address, bool on, MonotonicUs t) {
        model.advance(t, world.gpio, false);
        const std::array<std::uint16_t, 1> v{static_cast<std::uint16_t>(on ? 1 : 0)};
        return model.write(ModbusFunction::kWriteSingleCoil, address, v, t);
    }
    // coax on at full intensity, continuous, its power line high from kT0.
    void coax_full_on() {
        world.gpio.set_level(SimLine::kLightEnable, true, kT0);
        ASSERT_EQ(write_reg(2, 1000, kT0), 0);
        ASSERT_EQ(write_coil(0, true, kT0), 0);
    }
};

TEST_F(LightModelTest, FreshControllerReadsIdFirmwareAmbientAndNoFaults) {
    const pm::ControllerStatus st = model.status();
    EXPECT_EQ(st.device_id, 0x4C43);
    EXPECT_EQ(st.firmware, (pm::FirmwareVersion{1, 2}));
    EXPECT_FALSE(st.device_faults.any());
    for (const auto& ch : st.channels) {
        EXPECT_EQ(ch.temperature_0p1c, 250);
        EXPECT_FALSE(ch.faults.any());
    }
    EXPECT_EQ(model.settings(), pm::ControllerSettings{});
    EXPECT_FALSE(model.truth(LightChannel::kCoax).output_on);
}

TEST_F(LightModelTest, RefusesLikeTheDevice) {
    EXPECT_EQ(write_reg(2, 1001, kT0), 3);  // coax.intensity_permille out of range
    EXPECT_EQ(write_reg(2, 1000, kT0), 0);
    EXPECT_EQ(write_reg(3, 3, kT0), 3);      // strobe mode 3 does not exist
    EXPECT_EQ(write_reg(17, 0, kT0), 2);     // past the last holding register
    EXPECT_EQ(write_reg(4, 0, kT0), 2);      // half a strobe width
    EXPECT_EQ(write_reg(0, 5, kT0), 3);      // watchdog 5 ms: below 10
    EXPECT_EQ(write_coil(3, true, kT0), 2);  // no fourth channel
    EXPECT_EQ(model.settings().channel(LightChannel::kCoax).intensity_permille, 1000);

    EXPECT_EQ(model.check_read(ModbusFunction::kReadInputRegisters, 0, 9), 0);
    EXPECT_EQ(model.check_read(ModbusFunction::kReadInputRegisters, 0, 10), 2);
    EXPECT_EQ(model.check_read(ModbusFunction::kReadHoldingRegisters, 0, 17), 0);
    EXPECT_EQ(model.check_read(ModbusFunction::kReadCoils, 0, 3), 0);
    EXPECT_NE(model.check_read(ModbusFunction::kReadDiscreteInputs, 0, 1), 0);

    // FC 16 with one bad value changes nothing (all or nothing).
    const std::array<std::uint16_t, 5> block{400, 1, 0, 200, 1001};
    EXPECT_EQ(model.write(ModbusFunction::kWriteMultipleRegisters, 7, block, kT0), 3);
    EXPECT_EQ(model.settings().channel(LightChannel::kPhoto), pm::ChannelSettings{});
}

TEST_F(LightModelTest, WatchdogExpiresExactlyAtTheTimeoutAndClearsEnables) {
    coax_full_on();
    ASSERT_EQ(write_reg(0, 100, kT0), 0);  // arms from now
    model.advance(kT0 + ms(100) - 1, world.gpio, false);
    EXPECT_TRUE(model.settings().channel(LightChannel::kCoax).enabled);
    EXPECT_FALSE(model.status().device_faults.watchdog_expired);
    model.advance(kT0 + ms(100), world.gpio, false);
    EXPECT_FALSE(model.settings().channel(LightChannel::kCoax).enabled);
    EXPECT_FALSE(model.truth(LightChannel::kCoax).output_on);
    EXPECT_TRUE(model.status().device_faults.watchdog_expired);
    EXPECT_EQ(model.watchdog_expiries(), 1U);

    // The bit stays until the next feed (a change of the counter).
    ASSERT_EQ(write_reg(1, 0, kT0 + ms(150)), 0);  // same value as before: not a feed
    EXPECT_TRUE(model.status().device_faults.watchdog_expired);
    ASSERT_EQ(write_reg(1, 1, kT0 + ms(160)), 0);
    EXPECT_FALSE(model.status().device_faults.watchdog_expired);
    // Channels stay off until enabled again.
    EXPECT_FALSE(model.settings().channel(LightChannel::kCoax).enabled);
}

TEST_F(LightModelTest, RepeatingTheSameFeedValueDoesNotKeepTheLightsOn) {
    coax_full_on();
    ASSERT_EQ(write_reg(0, 100, kT0), 0);
    ASSERT_EQ(write_reg(1, 7, kT0 + ms(50)), 0);   // a feed: deadline kT0 + 150 ms
    ASSERT_EQ(write_reg(1, 7, kT0 + ms(120)), 0);  // stuck master: not a feed
    model.advance(kT0 + ms(149), world.gpio, false);
    EXPECT_TRUE(model.settings().channel(LightChannel::kCoax).enabled);
    model.advance(kT0 + ms(151), world.gpio, false);
    EXPECT_FALSE(model.settings().channel(LightChannel::kCoax).enabled);
}

TEST_F(LightModelTest, WatchdogOffNeverExpires) {
    coax_full_on();
    model.advance(kT0 + ms(120'000), world.gpio, false);
    EXPECT_TRUE(model.settings().channel(LightChannel::kCoax).enabled);
    EXPECT_EQ(model.watchdog_expiries(), 0U);
}

TEST_F(LightModelTest, HeatsTowardsTheSteadyStateWithTheTimeConstant) {
    coax_full_on();
    // 1 s = one time constant: 25 + 60 * (1 - e^-1) = 62.93 degC.
    model.advance(kT0 + ms(1000), world.gpio, false);
    EXPECT_GT(model.temperature_c(LightChannel::kCoax), 62.9);
    EXPECT_LT(model.temperature_c(LightChannel::kCoax), 63.0);
    EXPECT_EQ(model.status().channel(LightChannel::kCoax).temperature_0p1c, 629);
    // Channels that are off stay at ambient.
    EXPECT_DOUBLE_EQ(model.temperature_c(LightChannel::kPhoto), 25.0);
}

TEST_F(LightModelTest, HalfIntensityHalvesTheRise) {
    coax_full_on();
    ASSERT_EQ(write_reg(2, 500, kT0), 0);
    model.advance(kT0 + ms(10'000), world.gpio, false);  // 10 time constants: steady state 55 degC
    EXPECT_GT(model.temperature_c(LightChannel::kCoax), 54.99);
    EXPECT_LT(model.temperature_c(LightChannel::kCoax), 55.01);
}

TEST_F(LightModelTest, NoHeatWhileThePowerLineIsLow) {
    coax_full_on();
    world.gpio.set_level(SimLine::kLightEnable, false, kT0 + 1);
    model.advance(kT0 + ms(2000), world.gpio, false);
    EXPECT_LT(model.temperature_c(LightChannel::kCoax), 25.01);
    EXPECT_GE(model.temperature_c(LightChannel::kCoax), 25.0);
    EXPECT_TRUE(model.truth(LightChannel::kCoax).output_on);  // commanded on, but unpowered
}

TEST_F(LightModelTest, OverTemperatureTripsWithHysteresis) {
    coax_full_on();
    // 80 degC is crossed at tau * ln(60 / 5) = 2.485 s; the trip is seen at
    // the end of that 10 ms step, 2.49 s.
    model.advance(kT0 + ms(2480), world.gpio, false);
    EXPECT_FALSE(model.status().channel(LightChannel::kCoax).faults.over_temperature);
    EXPECT_TRUE(model.truth(LightChannel::kCoax).output_on);
    model.advance(kT0 + ms(2490), world.gpio, false);
    EXPECT_TRUE(model.status().channel(LightChannel::kCoax).faults.over_temperature);
    EXPECT_FALSE(model.truth(LightChannel::kCoax).output_on);
    EXPECT_TRUE(model.truth(LightChannel::kCoax).enabled);  // the coil stays as written
    EXPECT_EQ(model.truth(LightChannel::kCoax).fault_bits, pm::channel_fault::kOverTemperature);
    EXPECT_EQ(model.overtemp_trips(), 1U);
    // Cooling from ~80.03 to 70 degC takes ln(55.03 / 45) = 0.20 s.
    model.advance(kT0 + ms(2490 + 190), world.gpio, false);
    EXPECT_TRUE(model.status().channel(LightChannel::kCoax).faults.over_temperature);
    model.advance(kT0 + ms(2490 + 220), world.gpio, false);
    EXPECT_FALSE(model.status().channel(LightChannel::kCoax).faults.over_temperature);
    EXPECT_TRUE(model.truth(LightChannel::kCoax).output_on);  // still enabled: back on
}

TEST_F(LightModelTest, PulseModeHeatsByTheStrobeDutyCappedByMaxDuty) {
    world.gpio.set_level(SimLine::kLightEnable, true, kT0);
    // photo: full intensity, 1 ms pulses, max duty 1000; a strobe edge every
    // 10 ms -> duty 0.1 -> steady state 25 + 6 = 31 degC.
    const std::array<std::uint16_t, 5> block{1000, 1, 0, 1000, 1000};
    ASSERT_EQ(model.write(ModbusFunction::kWriteMultipleRegisters, 7, block, kT0), 0);
    ASSERT_EQ(write_coil(1, true, kT0), 0);
    for (MonotonicUs t = kT0; t < kT0 + ms(8000); t += ms(10)) {
        world.gpio.set_level(SimLine::kStrobe, true, t + ms(2));
        world.gpio.set_level(SimLine::kStrobe, false, t + ms(3));
        model.advance(t + ms(10), world.gpio, false);
    }
    EXPECT_GT(model.temperature_c(LightChannel::kPhoto), 30.9);
    EXPECT_LT(model.temperature_c(LightChannel::kPhoto), 31.1);
}

TEST_F(LightModelTest, ForcedOverTemperatureShutsEveryChannelOff) {
    coax_full_on();
    model.advance(kT0 + ms(10), world.gpio, true);
    for (const LightChannel c : pm::kAllLightChannels) {
        EXPECT_TRUE(model.status().channel(c).faults.over_temperature);
        EXPECT_FALSE(model.truth(c).output_on);
    }
    model.advance(kT0 + ms(20), world.gpio, false);
    EXPECT_TRUE(model.truth(LightChannel::kCoax).output_on);
    EXPECT_FALSE(model.status().channel(LightChannel::kCoax).faults.over_temperature);
}

}  // namespace
}  // namespace emask::sim
