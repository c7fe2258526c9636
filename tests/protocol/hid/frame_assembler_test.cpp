// FrameAssembler: reassembly of CentroidFrame parts and missing-part detection.
#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "emask/protocol/hid/frame_assembler.hpp"

namespace emask::protocol::hid {
namespace {

std::vector<SpotRecord> spots(std::size_t n) {
    std::vector<SpotRecord> v(n);
    for (std::size_t i = 0; i < n; ++i) v[i].id = static_cast<std::uint16_t>(i + 1);
    return v;
}

std::vector<CentroidFrame> parts(std::uint32_t seq, const std::vector<SpotRecord>& s, ReportSize size) {
    const FrameHeader h{seq, 1000U * seq, 500, 640, 480};
    std::vector<CentroidFrame> out;
    for (std::size_t p = 0; p < reports_per_frame(s.size(), size); ++p) {
        out.push_back(*make_frame_part(h, s, p, size));
    }
    return out;
}

TEST(HidFrameAssembler, ReassemblesAMultiPartFrame) {
    std::array<SpotRecord, 16> storage{};
    FrameAssembler fa(storage);
    const auto s = spots(5);
    const auto p = parts(1, s, ReportSize::kFullSpeed);
    ASSERT_EQ(p.size(), 3U);
    EXPECT_EQ(fa.accept(p[0]), FrameAssembler::Outcome::kPartStored);
    EXPECT_EQ(fa.accept(p[1]), FrameAssembler::Outcome::kPartStored);
    EXPECT_EQ(fa.accept(p[2]), FrameAssembler::Outcome::kFrameComplete);
    ASSERT_EQ(fa.spots().size(), 5U);
    for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(fa.spots()[i], s[i]);
    EXPECT_EQ(fa.header().frame_seq, 1U);
    EXPECT_EQ(fa.frames_complete(), 1U);
    EXPECT_EQ(fa.frames_incomplete(), 0U);
}

TEST(HidFrameAssembler, SinglePartAndEmptyFrames) {
    std::array<SpotRecord, 4> storage{};
    FrameAssembler fa(storage);
    EXPECT_EQ(fa.accept(parts(1, spots(0), ReportSize::kFullSpeed)[0]),
              FrameAssembler::Outcome::kFrameComplete);
    EXPECT_TRUE(fa.spots().empty());
    EXPECT_EQ(fa.accept(parts(2, spots(2), ReportSize::kFullSpeed)[0]),
              FrameAssembler::Outcome::kFrameComplete);
    EXPECT_EQ(fa.spots().size(), 2U);
    EXPECT_EQ(fa.frames_complete(), 2U);
}

TEST(HidFrameAssembler, MissingMiddlePartIsDetected) {
    std::array<SpotRecord, 16> storage{};
    FrameAssembler fa(storage);
    const auto p = parts(1, spots(5), ReportSize::kFullSpeed);
    EXPECT_EQ(fa.accept(p[0]), FrameAssembler::Outcome::kPartStored);
    EXPECT_EQ(fa.accept(p[2]), FrameAssembler::Outcome::kDropped);  // p[1] lost
    EXPECT_EQ(fa.frames_incomplete(), 1U);
    EXPECT_EQ(fa.parts_orphaned(), 1U);
    // The next frame is fine.
    const auto q = parts(2, spots(2), ReportSize::kFullSpeed);
    EXPECT_EQ(fa.accept(q[0]), FrameAssembler::Outcome::kFrameComplete);
    EXPECT_EQ(fa.frames_complete(), 1U);
}

TEST(HidFrameAssembler, MissingLastPartIsDetectedByTheNextFrame) {
    std::array<SpotRecord, 16> storage{};
    FrameAssembler fa(storage);
    const auto p = parts(1, spots(3), ReportSize::kFullSpeed);
    EXPECT_EQ(fa.accept(p[0]), FrameAssembler::Outcome::kPartStored);
    const auto q = parts(2, spots(1), ReportSize::kFullSpeed);
    EXPECT_EQ(fa.accept(q[0]), FrameAssembler::Outcome::kFrameComplete);
    EXPECT_EQ(fa.frames_incomplete(), 1U);
    EXPECT_EQ(fa.header().frame_seq, 2U);
}

TEST(HidFrameAssembler, MissingFirstPartOrphansTheRest) {
    std::array<SpotRecord, 16> storage{};
    FrameAssembler fa(storage);
    const auto p = parts(1, spots(5), ReportSize::kFullSpeed);
    EXPECT_EQ(fa.accept(p[1]), FrameAssembler::Outcome::kDropped);
    EXPECT_EQ(fa.accept(p[2]), FrameAssembler::Outcome::kDropped);
    EXPECT_EQ(fa.parts_orphaned(), 2U);
    EXPECT_EQ(fa.frames_incomplete(), 0U);  // never started
}

TEST(HidFrameAssembler, PartOfAnotherFrameIsNotSpliced) {
    std::array<SpotRecord, 16> storage{};
    FrameAssembler fa(storage);
    const auto a = parts(1, spots(5), ReportSize::kFullSpeed);
    const auto b = parts(2, spots(5), ReportSize::kFullSpeed);
    EXPECT_EQ(fa.accept(a[0]), FrameAssembler::Outcome::kPartStored);
    EXPECT_EQ(fa.accept(b[1]), FrameAssembler::Outcome::kDropped);  // same index, other frame
    EXPECT_EQ(fa.frames_incomplete(), 1U);
}

TEST(HidFrameAssembler, StorageOverflowIsCounted) {
    std::array<SpotRecord, 4> storage{};
    FrameAssembler fa(storage);
    const auto p = parts(1, spots(5), ReportSize::kFullSpeed);
    EXPECT_EQ(fa.accept(p[0]), FrameAssembler::Outcome::kDropped);
    EXPECT_EQ(fa.frames_overflowed(), 1U);
    EXPECT_EQ(fa.accept(p[1]), FrameAssembler::Outcome::kDropped);
    EXPECT_EQ(fa.accept(parts(2, spots(4), ReportSize::kFullSpeed)[0]), FrameAssembler::Outcome::kPartStored);
}

TEST(HidFrameAssembler, HighSpeedFrame) {
    std::array<SpotRecord, 200> storage{};
    FrameAssembler fa(storage);
    const auto s = spots(150);
    const auto p = parts(9, s, ReportSize::kHighSpeed);
    ASSERT_EQ(p.size(), 3U);  // 71 + 71 + 8
    EXPECT_EQ(fa.accept(p[0]), FrameAssembler::Outcome::kPartStored);
    EXPECT_EQ(fa.accept(p[1]), FrameAssembler::Outcome::kPartStored);
    EXPECT_EQ(fa.accept(p[2]), FrameAssembler::Outcome::kFrameComplete);
    ASSERT_EQ(fa.spots().size(), 150U);
    EXPECT_EQ(fa.spots()[149], s[149]);
}

}  // namespace
}  // namespace emask::protocol::hid
