// What the light controller's registers mean, as plain values: settings
// (coils + holding registers, written by the master) and status (input
// registers, written by the controller).
#pragma once

#include <array>
#include <cstdint>

#include "emask/protocol/modbus/light_channel.hpp"
#include "emask/protocol/modbus/values.hpp"

namespace emask::protocol::modbus {

struct ChannelSettings {
    bool enabled = false;
    std::uint16_t intensity_permille = 0;  // 0..1000
    StrobeMode strobe_mode = StrobeMode::kContinuous;
    std::uint32_t strobe_width_us = 100;             // 1..1'000'000
    std::uint16_t max_duty_permille = kPermilleMax;  // 0..1000, averaged on-time limit in strobe modes

    friend bool operator==(const ChannelSettings&, const ChannelSettings&) = default;
};

struct ControllerSettings {
    std::array<ChannelSettings, kLightChannelCount> channels{};
    std::uint16_t watchdog_timeout_ms = kWatchdogOff;  // 0 = off, else 10..60000
    std::uint16_t watchdog_feed = 0;                   // last counter the master wrote

    const ChannelSettings& channel(LightChannel c) const noexcept { return channels[index_of(c)]; }
    ChannelSettings& channel(LightChannel c) noexcept { return channels[index_of(c)]; }
    friend bool operator==(const ControllerSettings&, const ControllerSettings&) = default;
};

struct ChannelStatus {
    std::int16_t temperature_0p1c = 250;  // -550..1500
    ChannelFaults faults;
    friend bool operator==(const ChannelStatus&, const ChannelStatus&) = default;
};

struct ControllerStatus {
    std::uint16_t device_id = kEmaskLightDeviceId;
    FirmwareVersion firmware;
    DeviceFaults device_faults;
    std::array<ChannelStatus, kLightChannelCount> channels{};

    const ChannelStatus& channel(LightChannel c) const noexcept { return channels[index_of(c)]; }
    ChannelStatus& channel(LightChannel c) noexcept { return channels[index_of(c)]; }
    friend bool operator==(const ControllerStatus&, const ControllerStatus&) = default;
};

}  // namespace emask::protocol::modbus
