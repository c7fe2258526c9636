// The capacity arithmetic behind docs/protocol.md §1.10.
#include <gtest/gtest.h>

#include "emask/protocol/hid/capacity.hpp"

namespace emask::protocol::hid {
namespace {

constexpr auto kFs = ReportSize::kFullSpeed;
constexpr auto kHs = ReportSize::kHighSpeed;

TEST(HidCapacity, RecordsPerReport) {
    EXPECT_EQ(spots_per_report(kFs), 2U);
    EXPECT_EQ(spots_per_report(kHs), 71U);
    EXPECT_EQ(seeds_per_command(kFs), 6U);
    EXPECT_EQ(seeds_per_command(kHs), 126U);
    EXPECT_EQ(reply_payload_capacity(kFs), 55U);
    EXPECT_EQ(reply_payload_capacity(kHs), 1015U);
    EXPECT_EQ(blob_data_capacity(kFs), 55U);
    EXPECT_EQ(blob_data_capacity(kHs), 1015U);
    EXPECT_EQ(session_entries_per_reply(kFs), 2U);
    EXPECT_EQ(session_entries_per_reply(kHs), 50U);
    // The records really fit, and one more would not.
    EXPECT_LE(kCentroidHeaderBytes + 71 * kSpotRecordBytes, 1024U);
    EXPECT_GT(kCentroidHeaderBytes + 72 * kSpotRecordBytes, 1024U);
    EXPECT_LE(kCentroidHeaderBytes + 2 * kSpotRecordBytes, 64U);
    EXPECT_GT(kCentroidHeaderBytes + 3 * kSpotRecordBytes, 64U);
}

TEST(HidCapacity, ReportsPerFrame) {
    EXPECT_EQ(reports_per_frame(0, kFs), 1U);
    EXPECT_EQ(reports_per_frame(1, kFs), 1U);
    EXPECT_EQ(reports_per_frame(2, kFs), 1U);
    EXPECT_EQ(reports_per_frame(3, kFs), 2U);
    EXPECT_EQ(reports_per_frame(64, kFs), 32U);
    EXPECT_EQ(reports_per_frame(128, kFs), 64U);
    EXPECT_EQ(reports_per_frame(71, kHs), 1U);
    EXPECT_EQ(reports_per_frame(72, kHs), 2U);
    EXPECT_EQ(reports_per_frame(128, kHs), 2U);
    EXPECT_EQ(max_spots_per_frame(kFs), 510U);
    EXPECT_EQ(max_spots_per_frame(kHs), 18105U);
    EXPECT_TRUE(frame_fits(510, kFs));
    EXPECT_FALSE(frame_fits(511, kFs));
}

TEST(HidCapacity, SplitArithmetic) {
    EXPECT_EQ(first_spot_of_part(0, kFs), 0U);
    EXPECT_EQ(first_spot_of_part(3, kFs), 6U);
    EXPECT_EQ(first_spot_of_part(1, kHs), 71U);
    EXPECT_EQ(spots_in_part(5, 0, kFs), 2U);
    EXPECT_EQ(spots_in_part(5, 2, kFs), 1U);
    EXPECT_EQ(spots_in_part(5, 3, kFs), 0U);
    EXPECT_EQ(spots_in_part(150, 2, kHs), 8U);
    // Parts add up to the frame, for every size up to the maximum.
    for (ReportSize size : kReportSizes) {
        for (std::size_t total = 0; total <= 600; ++total) {
            std::size_t sum = 0;
            for (std::size_t p = 0; p < reports_per_frame(total, size); ++p)
                sum += spots_in_part(total, p, size);
            EXPECT_EQ(sum, total);
        }
    }
}

TEST(HidCapacity, MaxFrameRate) {
    EXPECT_DOUBLE_EQ(max_frame_rate_hz(64, kFs, 1000), 31.25);
    EXPECT_DOUBLE_EQ(max_frame_rate_hz(128, kFs, 1000), 15.625);
    EXPECT_DOUBLE_EQ(max_frame_rate_hz(64, kFs, 10000), 3.125);
    EXPECT_DOUBLE_EQ(max_frame_rate_hz(64, kHs, 1000), 1000.0);
    EXPECT_DOUBLE_EQ(max_frame_rate_hz(128, kHs, 1000), 500.0);
    EXPECT_DOUBLE_EQ(max_frame_rate_hz(64, kHs, 125), 8000.0);
    EXPECT_DOUBLE_EQ(max_frame_rate_hz(128, kHs, 125), 4000.0);
    EXPECT_DOUBLE_EQ(max_frame_rate_hz(0, kFs, 1000), 1000.0);
    EXPECT_DOUBLE_EQ(max_frame_rate_hz(64, kFs, 0), 0.0);
    EXPECT_DOUBLE_EQ(max_frame_rate_hz(511, kFs, 1000), 0.0);  // does not fit
}

}  // namespace
}  // namespace emask::protocol::hid
