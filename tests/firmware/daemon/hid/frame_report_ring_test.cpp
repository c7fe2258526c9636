// FrameReportRing: whole frames in, oldest report out, wake-up on post.
#include <gtest/gtest.h>
#include <poll.h>

#include <vector>

#include "daemon/hid/frame_report_ring.hpp"
#include "emask/protocol/hid/centroid_frame.hpp"
#include "hid_service_test_support.hpp"

namespace emask::firmware::daemon::testing {
namespace {

bool readable(int fd) {
    pollfd p{fd, POLLIN, 0};
    return ::poll(&p, 1, 0) == 1 && (p.revents & POLLIN);
}

TEST(HidFrameReportRing, PostsEveryPartInOrderWithTimes) {
    FrameReportRing ring(8, hid::ReportSize::kFullSpeed);
    const auto s = spots(5);  // 3 parts at N = 64 (2 spots each)
    ASSERT_EQ(ring.post(frame_header(42, 100), s, 200, 300), FrameReportRing::PostResult::kQueued);
    ASSERT_EQ(ring.size(), 3U);
    for (std::size_t p = 0; p < 3; ++p) {
        ASSERT_FALSE(ring.empty());
        const FrameReportRing::Slot slot = ring.front();
        const auto part = hid::decode_centroid_frame(slot.report);
        ASSERT_TRUE(part.ok());
        EXPECT_EQ(part->part_index, p);
        EXPECT_EQ(part->part_count, 3);
        EXPECT_EQ(part->frame.frame_seq, 42U);
        EXPECT_EQ(slot.last_part, p == 2);
        EXPECT_EQ(slot.times.mid_exposure_us, 100U);
        EXPECT_EQ(slot.times.dequeued_us, 200U);
        EXPECT_EQ(slot.times.tracked_us, 300U);
        ring.pop_front();
    }
    EXPECT_TRUE(ring.empty());
}

TEST(HidFrameReportRing, AFrameThatDoesNotFitWholeIsRefusedAndNothingQueued) {
    FrameReportRing ring(4, hid::ReportSize::kFullSpeed);
    ASSERT_EQ(ring.post(frame_header(1), spots(4), 0, 0), FrameReportRing::PostResult::kQueued);  // 2 parts
    EXPECT_EQ(ring.post(frame_header(2), spots(5), 0, 0), FrameReportRing::PostResult::kFull);    // 3 parts
    EXPECT_EQ(ring.size(), 2U);
    EXPECT_EQ(ring.post(frame_header(3), spots(3), 0, 0), FrameReportRing::PostResult::kQueued);  // fills it
    EXPECT_EQ(ring.size(), 4U);
    EXPECT_EQ(ring.post(frame_header(4), spots(0), 0, 0), FrameReportRing::PostResult::kFull);
}

TEST(HidFrameReportRing, OversizedAndInvalidFramesAreRefused) {
    FrameReportRing ring(512, hid::ReportSize::kFullSpeed);
    EXPECT_EQ(ring.post(frame_header(1), spots(511), 0, 0), FrameReportRing::PostResult::kOversized);
    auto bad = spots(3);
    bad[2].x_q10_px = 1 << 24;  // outside the 24-bit range
    EXPECT_EQ(ring.post(frame_header(2), bad, 0, 0), FrameReportRing::PostResult::kInvalid);
    EXPECT_TRUE(ring.empty());
    EXPECT_EQ(ring.post(frame_header(3), spots(510), 0, 0), FrameReportRing::PostResult::kQueued);
    EXPECT_EQ(ring.size(), 255U);
}

TEST(HidFrameReportRing, WakeFdIsReadableAfterAPostIntoAnEmptyRing) {
    FrameReportRing ring(8, hid::ReportSize::kHighSpeed);
    EXPECT_FALSE(readable(ring.wait_fd()));
    ASSERT_EQ(ring.post(frame_header(1), spots(1), 0, 0), FrameReportRing::PostResult::kQueued);
    EXPECT_TRUE(readable(ring.wait_fd()));
    ring.clear_wake();
    EXPECT_FALSE(readable(ring.wait_fd()));
    ring.pop_front();
    ASSERT_EQ(ring.post(frame_header(2), spots(1), 0, 0), FrameReportRing::PostResult::kQueued);
    EXPECT_TRUE(readable(ring.wait_fd()));
}

TEST(HidFrameReportRing, SlotsAreReusedAfterWrapping) {
    FrameReportRing ring(3, hid::ReportSize::kFullSpeed);
    for (std::uint32_t seq = 0; seq < 10; ++seq) {
        ASSERT_EQ(ring.post(frame_header(seq), spots(1), 0, 0), FrameReportRing::PostResult::kQueued);
        const auto part = hid::decode_centroid_frame(ring.front().report);
        ASSERT_TRUE(part.ok());
        EXPECT_EQ(part->frame.frame_seq, seq);
        ring.pop_front();
    }
}

}  // namespace
}  // namespace emask::firmware::daemon::testing
