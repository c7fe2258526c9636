// LightHealth from status() readings: which bits mean which fault, what the
// reason says, and what counts as a change worth an event.
#include <gtest/gtest.h>

#include <string>

#include "daemon/light/light_health.hpp"
#include "emask/protocol/hid/status.hpp"

namespace emask::firmware::daemon {
namespace {

namespace pm = protocol::modbus;
namespace fault = protocol::hid::fault;
using pm::LightChannel;

const std::string kUrl = "tcp:127.0.0.1:1502:1";

bool mentions(const std::string& text, const std::string& part) {
    return text.find(part) != std::string::npos;
}

drivers::LightStatus reading() {
    drivers::LightStatus s;
    for (pm::ChannelStatus& c : s.controller.channels) c.temperature_0p1c = 250;
    return s;
}

LightHealth from(const drivers::LightStatus& s) {
    LightHealth h;
    take_status(h, s, kUrl, 1234);
    return h;
}

TEST(LightHealth, AQuietReadingIsHealthy) {
    drivers::LightStatus s = reading();
    s.controller.channel(LightChannel::kLine).temperature_0p1c = 412;
    s.settings.channel(LightChannel::kPhoto).intensity_permille = 300;
    const LightHealth h = from(s);
    EXPECT_TRUE(h.connected);
    EXPECT_TRUE(h.healthy());
    EXPECT_EQ(h.fault_bits(), 0U);
    EXPECT_EQ(h.reason, "");
    EXPECT_DOUBLE_EQ(h.max_temperature_c, 41.2);
    EXPECT_EQ(h.settings.channel(LightChannel::kPhoto).intensity_permille, 300);
    EXPECT_EQ(h.updated_us, 1234U);
}

TEST(LightHealth, OverTemperatureIsItsOwnFault) {
    drivers::LightStatus s = reading();
    s.controller.channel(LightChannel::kPhoto).faults.over_temperature = true;
    const LightHealth h = from(s);
    EXPECT_TRUE(h.overtemp);
    EXPECT_FALSE(h.controller_fault);
    EXPECT_FALSE(h.healthy());
    EXPECT_EQ(h.fault_bits(), fault::kLightOvertemp);
    EXPECT_EQ(h.reason, "light controller on " + kUrl + ": photo over-temperature");
}

TEST(LightHealth, OtherChannelAndDeviceBitsAreControllerFaults) {
    drivers::LightStatus s = reading();
    s.controller.channel(LightChannel::kCoax).faults.led_open = true;
    s.controller.channel(LightChannel::kLine).faults.unknown_bits = 0x0100;
    s.controller.device_faults.watchdog_expired = true;
    const LightHealth h = from(s);
    EXPECT_FALSE(h.overtemp);
    EXPECT_TRUE(h.controller_fault);
    EXPECT_EQ(h.fault_bits(), fault::kLightFault);
    EXPECT_TRUE(mentions(h.reason, kUrl)) << h.reason;
    EXPECT_TRUE(mentions(h.reason, "coax LED open")) << h.reason;
    EXPECT_TRUE(mentions(h.reason, "line unknown fault bits 0x0100")) << h.reason;
    EXPECT_TRUE(mentions(h.reason, "watchdog expired")) << h.reason;
}

TEST(LightHealth, UnknownDeviceBitsAloneAreAFault) {
    drivers::LightStatus s = reading();
    s.controller.device_faults.unknown_bits = 0x8000;
    const LightHealth h = from(s);
    EXPECT_TRUE(h.controller_fault);
    EXPECT_TRUE(mentions(h.reason, "unknown device fault bits 0x8000")) << h.reason;
}

TEST(LightHealth, FaultBitsMapEachFlag) {
    LightHealth h;
    h.connected = true;
    h.comms_fault = true;
    EXPECT_EQ(h.fault_bits(), fault::kLightTimeout);
    h.overtemp = true;
    h.controller_fault = true;
    EXPECT_EQ(h.fault_bits(), fault::kLightTimeout | fault::kLightOvertemp | fault::kLightFault);
    EXPECT_FALSE(h.healthy());
}

TEST(LightHealth, ConditionIgnoresReadingsButNotFlagsOrReason) {
    drivers::LightStatus s = reading();
    const LightHealth a = from(s);
    s.controller.channel(LightChannel::kCoax).temperature_0p1c = 700;
    s.comms.requests = 99;
    LightHealth b = from(s);
    EXPECT_TRUE(same_condition(a, b)) << "a temperature alone is no event";
    b.comms_fault = true;
    EXPECT_FALSE(same_condition(a, b));
    b = a;
    b.reason = "x";
    EXPECT_FALSE(same_condition(a, b));
    b = a;
    b.connected = false;
    EXPECT_FALSE(same_condition(a, b));
}

}  // namespace
}  // namespace emask::firmware::daemon
