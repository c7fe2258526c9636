// Scheme dispatch of both factories, and the host side's error paths against
// the real hidapi (this machine has no emask appliance plugged in; a test
// that needs that skips itself when one is).
#include <gtest/gtest.h>

#include <string>

#include "emask/drivers/hid_endpoint.hpp"
#include "emask/drivers/hidapi_endpoint.hpp"
#include "emask/protocol/hid/report.hpp"

namespace emask::drivers {
namespace {

namespace hid = emask::protocol::hid;

bool mentions(const Status& st, const std::string& text) {
    return st.message().find(text) != std::string::npos;
}

bool appliance_plugged_in() {
    auto devices = enumerate_hid_devices(hid::kUsbVendorId, hid::kUsbProductId);
    return devices && !devices->empty();
}

TEST(HidFactory, DeviceSideRefusesHostAndUnknownSchemes) {
    auto host = open_hid_device_endpoint("hidapi:1209:e4a5", "usb.hid");
    ASSERT_FALSE(host);
    EXPECT_EQ(host.status().code(), StatusCode::kInvalidArgument);
    EXPECT_TRUE(mentions(host.status(), "hidapi: is the host side")) << host.status().message();

    auto other = open_hid_device_endpoint("socketcan:can0", "usb.hid");
    ASSERT_FALSE(other);
    EXPECT_EQ(other.status().code(), StatusCode::kInvalidArgument);
    EXPECT_TRUE(mentions(other.status(), "unknown device-side HID backend \"socketcan\""))
        << other.status().message();

    for (const char* text : {"", "hidg", "hidg:relative", "hidg:/dev/hidg0:100", "HIDG:/dev/hidg0"}) {
        auto ep = open_hid_device_endpoint(text, "usb.hid");
        ASSERT_FALSE(ep) << text;
        EXPECT_EQ(ep.status().code(), StatusCode::kInvalidArgument) << text;
        EXPECT_TRUE(mentions(ep.status(), "usb.hid")) << ep.status().message();
    }
}

TEST(HidFactory, HostSideRefusesDeviceAndUnknownSchemes) {
    auto device = open_hid_host_endpoint("hidg:/dev/hidg0", "host.hid");
    ASSERT_FALSE(device);
    EXPECT_EQ(device.status().code(), StatusCode::kInvalidArgument);
    EXPECT_TRUE(mentions(device.status(), "hidg: is the appliance side")) << device.status().message();
    auto other = open_hid_host_endpoint("tcp:127.0.0.1:1:1", "host.hid");
    ASSERT_FALSE(other);
    EXPECT_EQ(other.status().code(), StatusCode::kInvalidArgument);
}

TEST(HidFactory, HidsockWithoutASimulatorIsNotFoundOnEitherSide) {
    auto device = open_hid_device_endpoint("hidsock:/nonexistent/emask/hid.sock", "usb.hid");
    ASSERT_FALSE(device);
    EXPECT_EQ(device.status().code(), StatusCode::kNotFound);
    EXPECT_TRUE(mentions(device.status(), "usb.hid")) << device.status().message();
    auto host = open_hid_host_endpoint("hidsock:/nonexistent/emask/hid.sock", "host.hid");
    ASSERT_FALSE(host);
    EXPECT_EQ(host.status().code(), StatusCode::kNotFound);
    EXPECT_TRUE(mentions(host.status(), "is emask-sim running?")) << host.status().message();
}

TEST(HidApiHost, MalformedIdsAreInvalidArguments) {
    for (const char* text :
         {"hidapi:12x9:e4a5", "hidapi:1209", "hidapi:1209:e4a5z", "hidapi:0:0", "hidapi:12345:e4a5"}) {
        auto ep = open_hid_host_endpoint(text, "host.hid");
        ASSERT_FALSE(ep) << text;
        EXPECT_EQ(ep.status().code(), StatusCode::kInvalidArgument) << text;
    }
}

TEST(HidApiHost, NoDeviceIsNotFoundWithHints) {
    if (appliance_plugged_in()) GTEST_SKIP() << "an emask appliance is plugged in";
    auto ep = open_hid_host_endpoint("hidapi:1209:e4a5", "host.hid");
    ASSERT_FALSE(ep);
    EXPECT_EQ(ep.status().code(), StatusCode::kNotFound);
    EXPECT_TRUE(mentions(ep.status(), "host.hid = \"hidapi:1209:e4a5\"")) << ep.status().message();
    EXPECT_TRUE(mentions(ep.status(),
                         "no HID device 1209:e4a5 found (is the appliance plugged in? udev rule installed?)"))
        << ep.status().message();

    auto by_serial = open_hid_host_endpoint("hidapi:1209:E4A5:10000000deadbeef", "host.hid");
    ASSERT_FALSE(by_serial);
    EXPECT_EQ(by_serial.status().code(), StatusCode::kNotFound);
    EXPECT_TRUE(mentions(by_serial.status(), "no HID device 1209:e4a5")) << by_serial.status().message();
}

TEST(HidApiHost, EnumerationOfAbsentIdsIsEmptyNotAnError) {
    auto none = enumerate_hid_devices(0x1209, 0x0001);  // pid.codes' private-testing id
    if (none && !none->empty()) GTEST_SKIP() << "a 1209:0001 test device is plugged in";
    ASSERT_TRUE(none) << none.status().message();
    EXPECT_TRUE(none->empty());
    // Twice, so that the session is released and hidapi initialised again.
    auto again = enumerate_hid_devices(0x1209, 0x0001);
    ASSERT_TRUE(again) << again.status().message();
}

TEST(HidApiHost, ZeroIdsWouldMatchEverythingAndAreRefused) {
    auto any = enumerate_hid_devices(0, hid::kUsbProductId);
    ASSERT_FALSE(any);
    EXPECT_EQ(any.status().code(), StatusCode::kInvalidArgument);
    auto any_pid = enumerate_hid_devices(hid::kUsbVendorId, 0);
    ASSERT_FALSE(any_pid);
    EXPECT_EQ(any_pid.status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace emask::drivers
