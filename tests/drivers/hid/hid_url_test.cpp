#include <gtest/gtest.h>

#include <string>

#include "emask/drivers/hid_url.hpp"

namespace emask::drivers {
namespace {

using emask::protocol::hid::ReportSize;

bool mentions(const Status& st, const std::string& text) {
    return st.message().find(text) != std::string::npos;
}

TEST(HidUrl, HidgDefaultsToHighSpeedReports) {
    auto url = parse_hidg_url("hidg:/dev/hidg0", "usb.hid");
    ASSERT_TRUE(url) << url.status().message();
    EXPECT_EQ(url->path, "/dev/hidg0");
    EXPECT_EQ(url->report_size, ReportSize::kHighSpeed);
    EXPECT_EQ(url->url, "hidg:/dev/hidg0");
}

TEST(HidUrl, HidgTakesEitherReportSize) {
    auto full = parse_hidg_url("hidg:/dev/hidg1:64", "usb.hid");
    ASSERT_TRUE(full) << full.status().message();
    EXPECT_EQ(full->path, "/dev/hidg1");
    EXPECT_EQ(full->report_size, ReportSize::kFullSpeed);
    auto high = parse_hidg_url("hidg:/dev/hidg3:1024", "usb.hid");
    ASSERT_TRUE(high) << high.status().message();
    EXPECT_EQ(high->report_size, ReportSize::kHighSpeed);
}

TEST(HidUrl, HidgRejectsOtherSizes) {
    for (const char* text :
         {"hidg:/dev/hidg0:63", "hidg:/dev/hidg0:65", "hidg:/dev/hidg0:0", "hidg:/dev/hidg0:1023",
          "hidg:/dev/hidg0:1025", "hidg:/dev/hidg0:512", "hidg:/dev/hidg0:abc", "hidg:/dev/hidg0:-64"}) {
        auto url = parse_hidg_url(text, "usb.hid");
        ASSERT_FALSE(url) << text;
        EXPECT_EQ(url.status().code(), StatusCode::kInvalidArgument) << text;
        EXPECT_TRUE(mentions(url.status(), "must be 64 (full speed) or 1024")) << url.status().message();
        EXPECT_TRUE(mentions(url.status(), "usb.hid")) << url.status().message();
    }
}

TEST(HidUrl, HidgRejectsRelativePathsExtraFieldsAndOtherSchemes) {
    for (const char* text : {"hidg:hidg0", "hidg:", "hidg:/dev/hidg0:64:x", "hidapi:1209:e4a5", "hidg"}) {
        auto url = parse_hidg_url(text, "usb.hid");
        ASSERT_FALSE(url) << text;
        EXPECT_EQ(url.status().code(), StatusCode::kInvalidArgument) << text;
    }
    EXPECT_TRUE(mentions(parse_hidg_url("hidg:hidg0", "usb.hid").status(), "absolute"));
    EXPECT_TRUE(mentions(parse_hidg_url("hidg:/dev/hidg0:64:x", "usb.hid").status(), "too many fields"));
}

TEST(HidUrl, HidapiParsesIdsInHex) {
    auto url = parse_hidapi_url("hidapi:1209:e4a5", "host.hid");
    ASSERT_TRUE(url) << url.status().message();
    EXPECT_EQ(url->vendor_id, 0x1209);
    EXPECT_EQ(url->product_id, 0xE4A5);
    EXPECT_TRUE(url->serial.empty());

    auto upper = parse_hidapi_url("hidapi:0x1209:E4A5:10000000ab12cd34", "host.hid");
    ASSERT_TRUE(upper) << upper.status().message();
    EXPECT_EQ(upper->vendor_id, 0x1209);
    EXPECT_EQ(upper->product_id, 0xE4A5);
    EXPECT_EQ(upper->serial, "10000000ab12cd34");

    auto small = parse_hidapi_url("hidapi:1:ffff", "host.hid");
    ASSERT_TRUE(small) << small.status().message();
    EXPECT_EQ(small->vendor_id, 0x0001);
    EXPECT_EQ(small->product_id, 0xFFFF);
}

TEST(HidUrl, HidapiRejectsMalformedIds) {
    for (const char* text :
         {"hidapi:12g9:e4a5", "hidapi:1209:e4a5x", "hidapi:1209", "hidapi::e4a5",
          "hidapi:1209:", "hidapi:10000:e4a5", "hidapi:1209:10000", "hidapi:0:e4a5", "hidapi:1209:0000",
          "hidapi:-1:e4a5", "hidapi:1209:e4a5:", "hidapi:1209:e4a5:a:b"}) {
        auto url = parse_hidapi_url(text, "host.hid");
        ASSERT_FALSE(url) << text;
        EXPECT_EQ(url.status().code(), StatusCode::kInvalidArgument) << text;
        EXPECT_TRUE(mentions(url.status(), "host.hid")) << url.status().message();
    }
    EXPECT_TRUE(mentions(parse_hidapi_url("hidapi:12g9:e4a5", "k").status(), "vendor id \"12g9\""));
    EXPECT_TRUE(mentions(parse_hidapi_url("hidapi:1209:zz", "k").status(), "product id \"zz\""));
    EXPECT_TRUE(mentions(parse_hidapi_url("hidapi:0:e4a5", "k").status(), "would match any device"));
    EXPECT_TRUE(mentions(parse_hidapi_url("hidapi:1209:e4a5:a:b", "k").status(), "cannot contain ':'"));
}

TEST(HidUrl, FormatsUsbIdsLowercaseFourDigits) {
    EXPECT_EQ(format_usb_id(0x1209, 0xE4A5), "1209:e4a5");
    EXPECT_EQ(format_usb_id(0x0001, 0x00AB), "0001:00ab");
    EXPECT_EQ(format_usb_id(0xFFFF, 0x0000), "ffff:0000");
}

}  // namespace
}  // namespace emask::drivers
