// The pure parts of the HID endpoints: report checks, write outcomes,
// descriptor matching, hidraw paths and hidapi's strings.
#include <gtest/gtest.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <string>
#include <vector>

#include "emask/drivers/hid_endpoint.hpp"
#include "emask/drivers/hidapi_endpoint.hpp"
#include "emask/drivers/hidg_endpoint.hpp"

namespace emask::drivers {
namespace {

bool mentions(const Status& st, const std::string& text) {
    return st.message().find(text) != std::string::npos;
}

std::vector<std::uint8_t> report(std::size_t n, std::uint8_t id) {
    std::vector<std::uint8_t> r(n, 0);
    if (n > 0) r[0] = id;
    return r;
}

TEST(HidReportCheck, DeviceSendsInputReportsOfExactlyN) {
    for (std::uint8_t id : {0x01, 0x02, 0x03, 0x04}) {
        EXPECT_TRUE(validate_outgoing_report(report(64, id), ReportSize::kFullSpeed, HidSide::kDevice))
            << int(id);
        EXPECT_TRUE(validate_outgoing_report(report(1024, id), ReportSize::kHighSpeed, HidSide::kDevice))
            << int(id);
    }
    const Status command =
        validate_outgoing_report(report(64, 0x10), ReportSize::kFullSpeed, HidSide::kDevice);
    EXPECT_EQ(command.code(), StatusCode::kInvalidArgument);
    EXPECT_TRUE(mentions(command, "0x10 (Command) is not an input report")) << command.message();
}

TEST(HidReportCheck, HostSendsOutputReportsOnly) {
    EXPECT_TRUE(validate_outgoing_report(report(64, 0x10), ReportSize::kFullSpeed, HidSide::kHost));
    EXPECT_TRUE(validate_outgoing_report(report(1024, 0x10), ReportSize::kHighSpeed, HidSide::kHost));
    const Status frame = validate_outgoing_report(report(64, 0x01), ReportSize::kFullSpeed, HidSide::kHost);
    EXPECT_EQ(frame.code(), StatusCode::kInvalidArgument);
    EXPECT_TRUE(mentions(frame, "0x01 (CentroidFrame) is not an output report")) << frame.message();
}

TEST(HidReportCheck, UnknownIdsAreRefused) {
    for (std::uint8_t id : {0x00, 0x05, 0x0F, 0x11, 0xFF}) {
        for (HidSide side : {HidSide::kDevice, HidSide::kHost}) {
            const Status s = validate_outgoing_report(report(64, id), ReportSize::kFullSpeed, side);
            EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << int(id);
            EXPECT_TRUE(mentions(s, "is not defined by the protocol")) << s.message();
        }
    }
}

TEST(HidReportCheck, LengthMustBeExactlyN) {
    for (std::size_t n : {0U, 1U, 63U, 65U, 1023U, 1024U}) {
        const Status s = validate_outgoing_report(report(n, 0x01), ReportSize::kFullSpeed, HidSide::kDevice);
        EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << n;
        EXPECT_TRUE(mentions(s, "report is " + std::to_string(n) + " bytes, expected exactly 64"))
            << s.message();
    }
    for (std::size_t n : {0U, 64U, 1023U, 1025U}) {
        const Status s = validate_outgoing_report(report(n, 0x10), ReportSize::kHighSpeed, HidSide::kHost);
        EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << n;
        EXPECT_TRUE(mentions(s, "expected exactly 1024")) << s.message();
    }
}

TEST(HidReportCheck, ReceivedLengthMustBeExactlyN) {
    EXPECT_TRUE(check_received_length(64, ReportSize::kFullSpeed));
    EXPECT_TRUE(check_received_length(1024, ReportSize::kHighSpeed));
    for (std::size_t n : {0U, 1U, 63U, 65U, 1024U}) {
        const Status s = check_received_length(n, ReportSize::kFullSpeed);
        EXPECT_EQ(s.code(), StatusCode::kProtocol) << n;
        EXPECT_TRUE(mentions(s, "received a " + std::to_string(n) + "-byte report, expected 64"))
            << s.message();
    }
    EXPECT_EQ(check_received_length(64, ReportSize::kHighSpeed).code(), StatusCode::kProtocol);
    EXPECT_EQ(check_received_length(1023, ReportSize::kHighSpeed).code(), StatusCode::kProtocol);
}

TEST(HidReportCheck, StatesAndSidesHaveNames) {
    EXPECT_STREQ(to_string(HidLinkState::kUp), "up");
    EXPECT_STREQ(to_string(HidLinkState::kNoPeer), "no-peer");
    EXPECT_STREQ(to_string(HidLinkState::kDown), "down");
    EXPECT_STREQ(to_string(HidSide::kDevice), "device");
    EXPECT_STREQ(to_string(HidSide::kHost), "host");
}

TEST(HidgWriteOutcome, ClassifiesEveryWriteResult) {
    EXPECT_EQ(ESHUTDOWN, 108);  // what f_hid returns before/after a host; the notes' number
    EXPECT_EQ(classify_hidg_write(64, 0, 64), HidgWriteAction::kDone);
    EXPECT_EQ(classify_hidg_write(1024, 0, 1024), HidgWriteAction::kDone);
    // A truncating gadget (report_length 64 < N) and partial writes: reported, never completed.
    EXPECT_EQ(classify_hidg_write(64, 0, 1024), HidgWriteAction::kShortWrite);
    EXPECT_EQ(classify_hidg_write(63, 0, 64), HidgWriteAction::kShortWrite);
    EXPECT_EQ(classify_hidg_write(1, 0, 64), HidgWriteAction::kShortWrite);
    EXPECT_EQ(classify_hidg_write(0, 0, 64), HidgWriteAction::kShortWrite);
    EXPECT_EQ(classify_hidg_write(-1, EINTR, 64), HidgWriteAction::kRetry);
    EXPECT_EQ(classify_hidg_write(-1, EAGAIN, 64), HidgWriteAction::kWait);
    EXPECT_EQ(classify_hidg_write(-1, EWOULDBLOCK, 64), HidgWriteAction::kWait);
    EXPECT_EQ(classify_hidg_write(-1, ESHUTDOWN, 64), HidgWriteAction::kNoPeer);
    EXPECT_EQ(classify_hidg_write(-1, EPIPE, 64), HidgWriteAction::kNoPeer);
    EXPECT_EQ(classify_hidg_write(-1, ECONNRESET, 64), HidgWriteAction::kNoPeer);
    EXPECT_EQ(classify_hidg_write(-1, ENOTCONN, 64), HidgWriteAction::kNoPeer);
    EXPECT_EQ(classify_hidg_write(-1, ENODEV, 64), HidgWriteAction::kGone);
    EXPECT_EQ(classify_hidg_write(-1, ENXIO, 64), HidgWriteAction::kGone);
    EXPECT_EQ(classify_hidg_write(-1, EIO, 64), HidgWriteAction::kGone);
    EXPECT_EQ(classify_hidg_write(-1, EBADF, 64), HidgWriteAction::kGone);
    EXPECT_EQ(classify_hidg_write(-1, ENOSPC, 64), HidgWriteAction::kFail);
    EXPECT_EQ(classify_hidg_write(-1, EINVAL, 64), HidgWriteAction::kFail);
}

// docs/protocol.md §1.2, typed in by hand: the 55-byte descriptor for N = 64.
constexpr std::array<std::uint8_t, 55> kDocDescriptor64{
    0x06, 0x00, 0xFF, 0x09, 0x01, 0xA1, 0x01, 0x15, 0x00, 0x26, 0xFF,
    0x00, 0x75, 0x08, 0x85, 0x01, 0x09, 0x11, 0x95, 0x3F, 0x81, 0x02,  // CentroidFrame
    0x85, 0x02, 0x09, 0x12, 0x95, 0x3F, 0x81, 0x02,                    // Status
    0x85, 0x03, 0x09, 0x13, 0x95, 0x3F, 0x81, 0x02,                    // Reply
    0x85, 0x04, 0x09, 0x14, 0x95, 0x3F, 0x81, 0x02,                    // BlobChunk
    0x85, 0x10, 0x09, 0x20, 0x95, 0x3F, 0x91, 0x02,                    // Command
    0xC0};

// The same for N = 1024: every 95 3F becomes 96 FF 03.
std::vector<std::uint8_t> doc_descriptor_1024() {
    std::vector<std::uint8_t> out;
    for (std::size_t i = 0; i < kDocDescriptor64.size(); ++i) {
        if (kDocDescriptor64[i] == 0x95 && i + 1 < kDocDescriptor64.size() &&
            kDocDescriptor64[i + 1] == 0x3F) {
            out.insert(out.end(), {0x96, 0xFF, 0x03});
            ++i;
        } else {
            out.push_back(kDocDescriptor64[i]);
        }
    }
    return out;
}

TEST(HidDescriptorMatch, RecognisesBothProtocolDescriptors) {
    EXPECT_EQ(report_size_for_descriptor(kDocDescriptor64), ReportSize::kFullSpeed);
    const auto high = doc_descriptor_1024();
    ASSERT_EQ(high.size(), 60U);
    EXPECT_EQ(report_size_for_descriptor(high), ReportSize::kHighSpeed);
}

TEST(HidDescriptorMatch, AnythingElseIsNotOurs) {
    auto changed = std::vector<std::uint8_t>(kDocDescriptor64.begin(), kDocDescriptor64.end());
    changed[15] = 0x05;  // another report id
    EXPECT_FALSE(report_size_for_descriptor(changed));
    auto shorter = std::vector<std::uint8_t>(kDocDescriptor64.begin(), kDocDescriptor64.end() - 1);
    EXPECT_FALSE(report_size_for_descriptor(shorter));
    auto longer = std::vector<std::uint8_t>(kDocDescriptor64.begin(), kDocDescriptor64.end());
    longer.push_back(0xC0);
    EXPECT_FALSE(report_size_for_descriptor(longer));
    EXPECT_FALSE(report_size_for_descriptor({}));
    // A boot keyboard's first bytes.
    const std::vector<std::uint8_t> keyboard{0x05, 0x01, 0x09, 0x06, 0xA1, 0x01};
    EXPECT_FALSE(report_size_for_descriptor(keyboard));
}

TEST(HidrawPath, OnlyDevHidrawNodesAreOpened) {
    EXPECT_TRUE(is_hidraw_path("/dev/hidraw0"));
    EXPECT_TRUE(is_hidraw_path("/dev/hidraw17"));
    EXPECT_FALSE(is_hidraw_path("/dev/hidraw"));
    EXPECT_FALSE(is_hidraw_path("/dev/hidrawx"));
    EXPECT_FALSE(is_hidraw_path("/dev/hidraw1/"));
    EXPECT_FALSE(is_hidraw_path("/dev/hidraw1 "));
    EXPECT_FALSE(is_hidraw_path("/dev/hidg0"));
    EXPECT_FALSE(is_hidraw_path("/dev/usb/hiddev0"));
    EXPECT_FALSE(is_hidraw_path("1-1:1.0"));  // what the libusb backend calls a path
    EXPECT_FALSE(is_hidraw_path("/tmp/dev/hidraw0"));
    EXPECT_FALSE(is_hidraw_path(""));
    EXPECT_EQ(hidraw_descriptor_sysfs_path("/dev/hidraw3"),
              "/sys/class/hidraw/hidraw3/device/report_descriptor");
}

TEST(HidapiStrings, WideToUtf8) {
    EXPECT_EQ(wide_to_utf8(nullptr), "");
    EXPECT_EQ(wide_to_utf8(L""), "");
    EXPECT_EQ(wide_to_utf8(L"emask capture appliance"), "emask capture appliance");
    EXPECT_EQ(wide_to_utf8(L"\u00e9"), "\xC3\xA9");
    EXPECT_EQ(wide_to_utf8(L"\u20ac1"),
              "\xE2\x82\xAC"
              "1");
    EXPECT_EQ(wide_to_utf8(L"\U0001F600"), "\xF0\x9F\x98\x80");
    const wchar_t surrogate[] = {static_cast<wchar_t>(0xD800), L'a', 0};
    EXPECT_EQ(wide_to_utf8(surrogate),
              "\xEF\xBF\xBD"
              "a");
    const wchar_t too_big[] = {static_cast<wchar_t>(0x110000), 0};
    EXPECT_EQ(wide_to_utf8(too_big), "\xEF\xBF\xBD");
}

TEST(HidapiStrings, UnplugTextsMeanDisconnected) {
    EXPECT_TRUE(
        hidapi_error_means_unplugged("hid_read_timeout: unexpected poll error (device disconnected)"));
    EXPECT_TRUE(hidapi_error_means_unplugged(std::strerror(ENODEV)));
    EXPECT_TRUE(hidapi_error_means_unplugged(std::strerror(EIO)));
    EXPECT_TRUE(hidapi_error_means_unplugged(std::strerror(ESHUTDOWN)));
    EXPECT_FALSE(hidapi_error_means_unplugged("Success"));
    EXPECT_FALSE(hidapi_error_means_unplugged(std::strerror(EACCES)));
    EXPECT_FALSE(hidapi_error_means_unplugged(std::strerror(EINVAL)));
    EXPECT_FALSE(hidapi_error_means_unplugged(""));
}

}  // namespace
}  // namespace emask::drivers
