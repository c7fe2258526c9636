// Golden bytes from docs/sim/hid.md §2, written by hand.
#include "emask/protocol/sim/hid_wire.hpp"

#include <gtest/gtest.h>

#include <array>
#include <vector>

namespace emask::protocol::sim {
namespace {

using Bytes = std::vector<std::uint8_t>;
namespace hid = emask::protocol::hid;

Bytes encoded(Result<std::size_t> n, const std::array<std::uint8_t, kHidRecordMaxBytes>& buf) {
    EXPECT_TRUE(n);
    if (!n) return {};
    return Bytes(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(*n));
}

TEST(SimHidWire, ConfigIsTheDocumentedTwelveBytes) {
    std::array<std::uint8_t, kHidRecordMaxBytes> buf{};
    EXPECT_EQ(encoded(encode_hid_config(buf, {HidSpeed::kHigh, hid::ReportSize::kHighSpeed}), buf),
              (Bytes{0x01, 0, 0, 0, 0, 0, 0, 0, 0x02, 0, 0x00, 0x04}));
    EXPECT_EQ(encoded(encode_hid_config(buf, {HidSpeed::kFull, hid::ReportSize::kFullSpeed}), buf),
              (Bytes{0x01, 0, 0, 0, 0, 0, 0, 0, 0x01, 0, 0x40, 0x00}));

    const Bytes golden{0x01, 0, 0, 0, 0, 0, 0, 0, 0x02, 0, 0x40, 0x00};
    auto r = decode_hid_record(golden);
    ASSERT_TRUE(r) << r.error().message();
    EXPECT_EQ(r->type, HidRecordType::kConfig);
    EXPECT_EQ(r->config.speed, HidSpeed::kHigh);
    EXPECT_EQ(r->config.report_size, hid::ReportSize::kFullSpeed);
}

TEST(SimHidWire, ConfigRefusesWhatNoGadgetCanBe) {
    // 1024-byte reports do not fit a full-speed interrupt packet.
    const Bytes full_1024{0x01, 0, 0, 0, 0, 0, 0, 0, 0x01, 0, 0x00, 0x04};
    EXPECT_EQ(decode_hid_record(full_1024).error().code, ErrorCode::kInconsistent);
    std::array<std::uint8_t, kHidRecordMaxBytes> buf{};
    EXPECT_EQ(encode_hid_config(buf, {HidSpeed::kFull, hid::ReportSize::kHighSpeed}).error().code,
              ErrorCode::kInconsistent);
    const Bytes speed3{0x01, 0, 0, 0, 0, 0, 0, 0, 0x03, 0, 0x40, 0x00};
    EXPECT_STREQ(decode_hid_record(speed3).error().field, "HidConfig.speed");
    const Bytes size63{0x01, 0, 0, 0, 0, 0, 0, 0, 0x02, 0, 0x3f, 0x00};
    EXPECT_STREQ(decode_hid_record(size63).error().field, "HidConfig.report_bytes");
    const Bytes with_gen{0x01, 0, 0, 0, 1, 0, 0, 0, 0x02, 0, 0x40, 0x00};
    EXPECT_STREQ(decode_hid_record(with_gen).error().field, "HidConfig.generation");
    const Bytes short_config{0x01, 0, 0, 0, 0, 0, 0, 0, 0x02, 0, 0x40};
    EXPECT_STREQ(decode_hid_record(short_config).error().field, "HidRecord.length");
    EXPECT_EQ(encode_hid_config(std::span(buf.data(), 11), {HidSpeed::kHigh, hid::ReportSize::kFullSpeed})
                  .error()
                  .code,
              ErrorCode::kWrongLength);
}

TEST(SimHidWire, ReportCarriesTheExactReportBytesAfterAnEightByteHeader) {
    std::array<std::uint8_t, kHidRecordMaxBytes> buf{};
    Bytes report(64, 0);
    report[0] = 0x01;
    report[1] = 0xAB;
    report[63] = 0xCD;
    const Bytes rec = encoded(encode_hid_report(buf, 0x04030201U, report), buf);
    ASSERT_EQ(rec.size(), 72U);
    EXPECT_EQ(Bytes(rec.begin(), rec.begin() + 10),
              (Bytes{0x02, 0, 0, 0, 0x01, 0x02, 0x03, 0x04, 0x01, 0xAB}));
    EXPECT_EQ(rec[71], 0xCD);

    auto r = decode_hid_record(rec);
    ASSERT_TRUE(r) << r.error().message();
    EXPECT_EQ(r->type, HidRecordType::kReport);
    EXPECT_EQ(r->generation, 0x04030201U);
    EXPECT_EQ(Bytes(r->report.begin(), r->report.end()), report);

    Bytes big(1024, 0x5A);
    const Bytes rec_big = encoded(encode_hid_report(buf, 7, big), buf);
    ASSERT_EQ(rec_big.size(), 1032U);
    auto rb = decode_hid_record(rec_big);
    ASSERT_TRUE(rb);
    EXPECT_EQ(rb->report.size(), 1024U);
    EXPECT_EQ(rb->report[1023], 0x5A);
}

TEST(SimHidWire, ReportOfAnotherLengthIsRefused) {
    std::array<std::uint8_t, kHidRecordMaxBytes> buf{};
    Bytes report(63, 0x01);
    EXPECT_STREQ(encode_hid_report(buf, 0, report).error().field, "HidReport.length");
    Bytes rec(8 + 65, 0);
    rec[0] = 0x02;
    EXPECT_STREQ(decode_hid_record(rec).error().field, "HidReport.length");
    rec.resize(8);  // a report record with no report at all
    EXPECT_STREQ(decode_hid_record(rec).error().field, "HidReport.length");
    Bytes report64(64, 0x01);
    EXPECT_EQ(encode_hid_report(std::span(buf.data(), 71), 0, report64).error().code,
              ErrorCode::kWrongLength);
}

TEST(SimHidWire, SignalsAreHeadersOnly) {
    std::array<std::uint8_t, kHidRecordMaxBytes> buf{};
    EXPECT_EQ(encoded(encode_hid_signal(buf, HidRecordType::kCollected, 5), buf),
              (Bytes{0x03, 0, 0, 0, 5, 0, 0, 0}));
    EXPECT_EQ(encoded(encode_hid_signal(buf, HidRecordType::kRead, 0x100), buf),
              (Bytes{0x04, 0, 0, 0, 0, 1, 0, 0}));
    EXPECT_EQ(encoded(encode_hid_signal(buf, HidRecordType::kWake, 0), buf),
              (Bytes{0x06, 0, 0, 0, 0, 0, 0, 0}));
    EXPECT_EQ(encode_hid_signal(buf, HidRecordType::kLink, 0).error().code, ErrorCode::kUnknownOpcode);

    auto r = decode_hid_record(Bytes{0x04, 0, 0, 0, 9, 0, 0, 0});
    ASSERT_TRUE(r);
    EXPECT_EQ(r->type, HidRecordType::kRead);
    EXPECT_EQ(r->generation, 9U);
    EXPECT_STREQ(decode_hid_record(Bytes{0x03, 0, 0, 0, 9, 0, 0, 0, 0}).error().field, "HidRecord.length");
}

TEST(SimHidWire, LinkIsTheDocumentedSixteenBytes) {
    std::array<std::uint8_t, kHidRecordMaxBytes> buf{};
    HidLink up{HidLinkStatus::kUp, true, {HidSpeed::kHigh, hid::ReportSize::kHighSpeed}, 125};
    EXPECT_EQ(encoded(encode_hid_link(buf, 3, up), buf),
              (Bytes{0x05, 0, 0, 0, 3, 0, 0, 0, 0x01, 0x02, 0x00, 0x04, 0x7D, 0, 0, 0}));
    HidLink out{HidLinkStatus::kUnplugged, false, {}, 0};
    EXPECT_EQ(encoded(encode_hid_link(buf, 4, out), buf),
              (Bytes{0x05, 0, 0, 0, 4, 0, 0, 0, 0x02, 0, 0, 0, 0, 0, 0, 0}));

    auto r = decode_hid_record(Bytes{0x05, 0, 0, 0, 2, 0, 0, 0, 0x00, 0x01, 0x40, 0x00, 0xE8, 0x03, 0, 0});
    ASSERT_TRUE(r) << r.error().message();
    EXPECT_EQ(r->type, HidRecordType::kLink);
    EXPECT_EQ(r->generation, 2U);
    EXPECT_EQ(r->link.status, HidLinkStatus::kNoPeer);
    EXPECT_TRUE(r->link.has_config);
    EXPECT_EQ(r->link.config.speed, HidSpeed::kFull);
    EXPECT_EQ(r->link.config.report_size, hid::ReportSize::kFullSpeed);
    EXPECT_EQ(r->link.interval_us, 1000U);
}

TEST(SimHidWire, LinkRefusesInconsistentFields) {
    // up without a config
    EXPECT_STREQ(decode_hid_record(Bytes{0x05, 0, 0, 0, 2, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0}).error().field,
                 "HidLink.speed");
    // status 3
    EXPECT_STREQ(decode_hid_record(Bytes{0x05, 0, 0, 0, 2, 0, 0, 0, 3, 0, 0, 0, 0, 0, 0, 0}).error().field,
                 "HidLink.status");
    // a config with interval 0
    EXPECT_STREQ(decode_hid_record(Bytes{0x05, 0, 0, 0, 2, 0, 0, 0, 1, 2, 0x40, 0, 0, 0, 0, 0}).error().field,
                 "HidLink.interval_us");
    // no config but an interval
    EXPECT_STREQ(decode_hid_record(Bytes{0x05, 0, 0, 0, 2, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0}).error().field,
                 "HidLink.interval_us");
    // full speed, 1024
    EXPECT_EQ(decode_hid_record(Bytes{0x05, 0, 0, 0, 2, 0, 0, 0, 1, 1, 0, 4, 1, 0, 0, 0}).error().code,
              ErrorCode::kInconsistent);
    // size 100
    EXPECT_STREQ(decode_hid_record(Bytes{0x05, 0, 0, 0, 2, 0, 0, 0, 1, 2, 100, 0, 1, 0, 0, 0}).error().field,
                 "HidLink.report_bytes");
    std::array<std::uint8_t, kHidRecordMaxBytes> buf{};
    EXPECT_EQ(encode_hid_link(buf, 0, HidLink{HidLinkStatus::kUp, false, {}, 0}).error().code,
              ErrorCode::kInconsistent);
}

TEST(SimHidWire, HeaderErrorsNameTheField) {
    EXPECT_STREQ(decode_hid_record(Bytes{0x03, 0, 0, 0, 0, 0, 0}).error().field, "HidRecord");
    EXPECT_STREQ(decode_hid_record(Bytes{0x00, 0, 0, 0, 0, 0, 0, 0}).error().field, "HidRecord.type");
    EXPECT_STREQ(decode_hid_record(Bytes{0x07, 0, 0, 0, 0, 0, 0, 0}).error().field, "HidRecord.type");
    const auto e = decode_hid_record(Bytes{0x03, 0, 1, 0, 0, 0, 0, 0}).error();
    EXPECT_EQ(e.code, ErrorCode::kBadMagic);
    EXPECT_EQ(e.offset, 2U);
}

}  // namespace
}  // namespace emask::protocol::sim
