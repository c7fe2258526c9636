#include "daemon/light/light_health.hpp"

#include <algorithm>
#include <cstdio>

#include "emask/protocol/hid/status.hpp"

namespace emask::firmware::daemon {

namespace pm = protocol::modbus;

namespace {

std::string hex16(std::uint16_t bits) {
    char text[8];
    std::snprintf(text, sizeof text, "0x%04X", static_cast<unsigned>(bits));
    return text;
}

void add(std::string& list, const std::string& item) {
    if (!list.empty()) list += ", ";
    list += item;
}

// Every fault other than over-temperature, by name. No readings in the text:
// the reason must only change when a fault comes or goes (each change is an
// event).
void describe_channel(std::string& list, pm::LightChannel channel, const pm::ChannelFaults& f) {
    const std::string name = pm::to_string(channel);
    if (f.over_temperature) add(list, name + " over-temperature");
    if (f.led_open) add(list, name + " LED open");
    if (f.led_short) add(list, name + " LED short");
    if (f.over_current) add(list, name + " over-current");
    if (f.unknown_bits != 0) add(list, name + " unknown fault bits " + hex16(f.unknown_bits));
}

void describe_device(std::string& list, const pm::DeviceFaults& f) {
    if (f.supply_under_voltage) add(list, "supply under-voltage");
    if (f.watchdog_expired) add(list, "watchdog expired (lights were switched off)");
    if (f.supply_over_voltage) add(list, "supply over-voltage");
    if (f.config_invalid) add(list, "configuration invalid (defaults loaded)");
    if (f.unknown_bits != 0) add(list, "unknown device fault bits " + hex16(f.unknown_bits));
}

}  // namespace

std::uint32_t LightHealth::fault_bits() const noexcept {
    std::uint32_t bits = 0;
    if (overtemp) bits |= protocol::hid::fault::kLightOvertemp;
    if (controller_fault) bits |= protocol::hid::fault::kLightFault;
    if (comms_fault) bits |= protocol::hid::fault::kLightTimeout;
    return bits;
}

void take_status(LightHealth& health, const drivers::LightStatus& status, const std::string& url,
                 drivers::MonotonicUs now_us) {
    bool overtemp = false;
    bool other = status.controller.device_faults.any();
    double hottest = status.temperature_c(pm::kAllLightChannels[0]);
    std::string faults;
    for (const pm::LightChannel c : pm::kAllLightChannels) {
        const pm::ChannelFaults& f = status.controller.channel(c).faults;
        overtemp = overtemp || f.over_temperature;
        pm::ChannelFaults without_overtemp = f;
        without_overtemp.over_temperature = false;
        other = other || without_overtemp.any();
        hottest = std::max(hottest, status.temperature_c(c));
        describe_channel(faults, c, f);
    }
    describe_device(faults, status.controller.device_faults);

    health.connected = true;
    health.overtemp = overtemp;
    health.controller_fault = other;
    health.max_temperature_c = hottest;
    health.settings = status.settings;
    health.comms = status.comms;
    health.updated_us = now_us;
    health.reason = faults.empty() ? std::string() : "light controller on " + url + ": " + faults;
}

bool same_condition(const LightHealth& a, const LightHealth& b) noexcept {
    return a.connected == b.connected && a.overtemp == b.overtemp &&
           a.controller_fault == b.controller_fault && a.comms_fault == b.comms_fault && a.reason == b.reason;
}

}  // namespace emask::firmware::daemon
