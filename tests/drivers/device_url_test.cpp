#include <gtest/gtest.h>

#include "emask/drivers/device_url.hpp"

namespace emask::drivers {
namespace {

TEST(DeviceUrl, SplitsSchemeAndFields) {
    auto url = parse_device_url("rtu:/dev/ttyUSB0:115200:8N1:1", "light.modbus");
    ASSERT_TRUE(url) << url.status().message();
    EXPECT_EQ(url->scheme, "rtu");
    ASSERT_EQ(url->fields.size(), 4U);
    EXPECT_EQ(url->fields[0], "/dev/ttyUSB0");
    EXPECT_EQ(url->fields[3], "1");
    EXPECT_EQ(url->field(1), "115200");
    EXPECT_EQ(url->field(7, "dflt"), "dflt");
    EXPECT_EQ(url->text, "rtu:/dev/ttyUSB0:115200:8N1:1");
}

TEST(DeviceUrl, KeepsEmptyFieldsSoPositionsStayMeaningful) {
    auto url = parse_device_url("hidapi:1209:e4a5:", "hid");
    ASSERT_TRUE(url);
    ASSERT_EQ(url->fields.size(), 3U);
    EXPECT_EQ(url->field(2, "any"), "any");
}

TEST(DeviceUrl, RejectsMalformedUrlsNamingTheKey) {
    for (const char* bad : {"", "can0", ":can0", "socketcan:", "Sock et:x", "CAN:can0"}) {
        auto url = parse_device_url(bad, "devices.can");
        ASSERT_FALSE(url) << bad;
        EXPECT_EQ(url.status().code(), StatusCode::kInvalidArgument);
        EXPECT_NE(url.status().message().find("devices.can"), std::string::npos) << url.status().message();
    }
}

TEST(DeviceUrl, IntegerFieldsHonourBothBounds) {
    EXPECT_EQ(*parse_int_field("1", 1, 127, "node"), 1);
    EXPECT_EQ(*parse_int_field("127", 1, 127, "node"), 127);
    EXPECT_FALSE(parse_int_field("0", 1, 127, "node"));
    EXPECT_FALSE(parse_int_field("128", 1, 127, "node"));
    EXPECT_FALSE(parse_int_field("12x", 1, 127, "node"));
    EXPECT_FALSE(parse_int_field("", 1, 127, "node"));
    auto bad = parse_int_field("300", 1, 127, "turntable.node");
    EXPECT_NE(bad.status().message().find("turntable.node"), std::string::npos);
}

TEST(DeviceUrl, HexFields) {
    EXPECT_EQ(*parse_hex_field("1209", 0xFFFF, "vid"), 0x1209U);
    EXPECT_EQ(*parse_hex_field("0xE4A5", 0xFFFF, "pid"), 0xE4A5U);
    EXPECT_EQ(*parse_hex_field("ffff", 0xFFFF, "pid"), 0xFFFFU);
    auto over = parse_hex_field("10000", 0xFFFF, "pid");
    ASSERT_FALSE(over);
    EXPECT_NE(over.status().message().find("max 0xffff"), std::string::npos) << over.status().message();
    EXPECT_FALSE(parse_hex_field("xyz", 0xFFFF, "pid"));
}

}  // namespace
}  // namespace emask::drivers
