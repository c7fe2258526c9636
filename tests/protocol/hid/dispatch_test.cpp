// peek_report_id() and decode_input_report().
#include <gtest/gtest.h>

#include <variant>

#include "emask/protocol/hid/input_report.hpp"
#include "test_util.hpp"

namespace emask::protocol::hid {
namespace {

using test::Bytes;
using test::expect_error;
using test::report;

TEST(HidDispatch, PeekReportId) {
    EXPECT_EQ(*peek_report_id(report({0x01}, 64)), ReportId::kCentroidFrame);
    EXPECT_EQ(*peek_report_id(report({0x02}, 1024)), ReportId::kStatus);
    EXPECT_EQ(*peek_report_id(report({0x03}, 64)), ReportId::kReply);
    EXPECT_EQ(*peek_report_id(report({0x04}, 64)), ReportId::kBlobChunk);
    EXPECT_EQ(*peek_report_id(report({0x10}, 64)), ReportId::kCommand);
    for (int id = 0; id < 256; ++id) {
        if (find_report_spec(static_cast<std::uint8_t>(id))) continue;
        expect_error(peek_report_id(report({static_cast<std::uint8_t>(id)}, 64)), ErrorCode::kUnknownReport,
                     "Report.id", 0);
    }
    for (std::size_t n : test::kBadLengths) {
        expect_error(peek_report_id(report({0x01}, n)), ErrorCode::kWrongLength, "Report", n);
    }
}

TEST(HidDispatch, DecodeInputReportPicksTheType) {
    auto f = decode_input_report(report({0x01, 0x00, 0x01, 0x00}, 64));
    ASSERT_TRUE(f.ok());
    EXPECT_TRUE(std::holds_alternative<CentroidFrame>(*f));
    auto s = decode_input_report(report({0x02, 0x01}, 1024));
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(std::get<Status>(*s).state, DaemonState::kIdle);
    auto r = decode_input_report(report({0x03, 0x00, 0x00, 0x01, 0x00, 0x00, 0x01}, 64));
    ASSERT_TRUE(r.ok());
    EXPECT_TRUE(std::holds_alternative<Reply>(*r));
    auto c = decode_input_report(report({0x04}, 64));
    ASSERT_TRUE(c.ok());
    EXPECT_TRUE(std::holds_alternative<BlobChunk>(*c));
}

TEST(HidDispatch, DecodeInputReportRefusesOutputAndBadReports) {
    expect_error(decode_input_report(report({0x10, 0x00, 0x00, 0x01}, 64)), ErrorCode::kUnknownReport,
                 "Report.id", 0);
    expect_error(decode_input_report(report({0x05}, 64)), ErrorCode::kUnknownReport, "Report.id", 0);
    expect_error(decode_input_report(report({0x01}, 63)), ErrorCode::kWrongLength, "Report", 63);
    // Errors of the specific decoder come through unchanged.
    expect_error(decode_input_report(report({0x02, 0x07}, 64)), ErrorCode::kFieldOutOfRange, "Status.state",
                 1);
}

}  // namespace
}  // namespace emask::protocol::hid
