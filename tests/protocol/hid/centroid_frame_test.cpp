// CentroidFrame (docs/protocol.md §1.4): golden vectors both ways, every
// field's bounds, the split rule, and the fixed-point helpers.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "emask/protocol/hid/centroid_frame.hpp"
#include "test_util.hpp"

namespace emask::protocol::hid {
namespace {

using test::Bytes;
using test::encoded;
using test::expect_error;
using test::report;

// The example of §1.4: part 0 of 2 of a 3-spot frame, at 64 bytes.
const Bytes kGoldenPart0 = report(
    {
        0x01,
        0x00,
        0x02,
        0x02,  // id, part 0, of 2, 2 spots here
        0x78,
        0x56,
        0x34,
        0x12,  // frame_seq 0x12345678
        0x00,
        0x00,
        0x00,
        0x00,
        0x01,
        0x00,
        0x00,
        0x00,  // timestamp 2^32 us
        0xD0,
        0x07,
        0x00,
        0x00,  // exposure 2000 us
        0x00,
        0x05,
        0x00,
        0x04,  // 1280 x 1024 px
        0x03,
        0x00,  // total_spots 3
        // spot 7: tracked, quality 2 px, x 1.5 px, y -2 px, 1000 DN
        0x07,
        0x00,
        0x00,
        0x20,
        0x00,
        0x06,
        0x00,
        0x00,
        0xF8,
        0xFF,
        0xE8,
        0x03,
        0x00,
        0x00,
        // spot 9: predicted + merged + near edge, x -8192 px, y 8192 - 1/1024 px
        0x09,
        0x00,
        0x0F,
        0x00,
        0x00,
        0x00,
        0x80,
        0xFF,
        0xFF,
        0x7F,
        0xFF,
        0xFF,
        0xFF,
        0xFF,
    },
    64);

CentroidFrame golden_part0() {
    CentroidFrame f;
    f.frame = FrameHeader{0x12345678, 0x0000000100000000ULL, 2000, 1280, 1024};
    f.part_index = 0;
    f.part_count = 2;
    f.total_spots = 3;
    f.spot_count = 2;
    f.spots[0] = SpotRecord{7, SpotState::kTracked, false, false, 0x20, 1536, -2048, 1000};
    f.spots[1] = SpotRecord{9, SpotState::kPredicted, true, true, 0, -8388608, 8388607, 0xFFFFFFFF};
    return f;
}

// Part 1 of the same frame at 64 bytes: the remaining spot (reacquired,
// x = y = 0).
const Bytes kGoldenPart1 = report(
    {
        0x01, 0x01, 0x02, 0x01,                          // part 1 of 2, 1 spot
        0x78, 0x56, 0x34, 0x12,                          //
        0x00, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00,  //
        0xD0, 0x07, 0x00, 0x00, 0x00, 0x05, 0x00, 0x04, 0x03, 0x00, 0x0B, 0x00,
        0x02, 0xFF, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00,
    },
    64);

// A 1-spot frame at 1024 bytes (one part): the same layout, more padding.
const Bytes kGoldenHighSpeed = report(
    {
        0x01, 0x00, 0x01, 0x01,                          // part 0 of 1, 1 spot
        0xFF, 0xFF, 0xFF, 0xFF,                          // frame_seq max
        0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF,  // timestamp max
        0x00, 0x00, 0x00, 0x00,                          // exposure 0
        0xFF, 0xFF, 0x00, 0x00,                          // 65535 x 0 px
        0x01, 0x00,                                      // total 1
        0xFF, 0xFF, 0x01, 0x10, 0xFF, 0xFF, 0xFF, 0x01, 0x00, 0x00, 0x04, 0x03, 0x02, 0x01,
    },
    1024);

CentroidFrame golden_high_speed() {
    CentroidFrame f;
    f.frame = FrameHeader{0xFFFFFFFF, 0xFFFFFFFFFFFFFFFFULL, 0, 65535, 0};
    f.part_count = 1;
    f.total_spots = 1;
    f.spot_count = 1;
    // lost, quality 1 px, x = -1/1024 px, y = 1/1024 px
    f.spots[0] = SpotRecord{0xFFFF, SpotState::kLost, false, false, 0x10, -1, 1, 0x01020304};
    return f;
}

TEST(HidCentroidFrame, GoldenPart0BothWays) {
    EXPECT_EQ(encoded(golden_part0(), 64), kGoldenPart0);
    auto d = decode_centroid_frame(kGoldenPart0);
    ASSERT_TRUE(d.ok()) << d.error().message();
    EXPECT_EQ(*d, golden_part0());
    EXPECT_EQ(d->spots[1].x_q10_px, kCoordMinQ10);
    EXPECT_EQ(d->spots[1].y_q10_px, kCoordMaxQ10);
}

TEST(HidCentroidFrame, GoldenPart1BothWays) {
    CentroidFrame f = golden_part0();
    f.part_index = 1;
    f.spot_count = 1;
    f.spots[0] = SpotRecord{11, SpotState::kReacquired, false, false, 0xFF, 0, 0, 1};
    EXPECT_EQ(encoded(f, 64), kGoldenPart1);
    auto d = decode_centroid_frame(kGoldenPart1);
    ASSERT_TRUE(d.ok()) << d.error().message();
    EXPECT_EQ(*d, f);
}

TEST(HidCentroidFrame, GoldenHighSpeedBothWays) {
    EXPECT_EQ(encoded(golden_high_speed(), 1024), kGoldenHighSpeed);
    auto d = decode_centroid_frame(kGoldenHighSpeed);
    ASSERT_TRUE(d.ok()) << d.error().message();
    EXPECT_EQ(*d, golden_high_speed());
}

TEST(HidCentroidFrame, EmptyFrameIsOneReport) {
    const Bytes golden = report({0x01, 0x00, 0x01, 0x00, 0x05, 0, 0, 0, 0x10, 0, 0, 0, 0, 0, 0, 0, 0x64}, 64);
    CentroidFrame f;
    f.frame.frame_seq = 5;
    f.frame.timestamp_us = 16;
    f.frame.exposure_us = 100;
    EXPECT_EQ(encoded(f, 64), golden);
    auto d = decode_centroid_frame(golden);
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(*d, f);
}

TEST(HidCentroidFrame, WrongLengthsRefused) {
    for (std::size_t n : test::kBadLengths) {
        Bytes b = kGoldenPart0;
        b.resize(n, 0);
        expect_error(decode_centroid_frame(b), ErrorCode::kWrongLength, "CentroidFrame", n);
        Bytes out(n);
        expect_error(encode(golden_part0(), out), ErrorCode::kWrongLength, "CentroidFrame", n);
    }
}

TEST(HidCentroidFrame, OtherReportIdsRefused) {
    for (int id = 0; id < 256; ++id) {
        if (id == 0x01) continue;
        Bytes b = kGoldenPart0;
        b[0] = static_cast<std::uint8_t>(id);
        expect_error(decode_centroid_frame(b), ErrorCode::kUnknownReport, "CentroidFrame.report_id", 0);
    }
}

TEST(HidCentroidFrame, PartCountZeroRefused) {
    Bytes b = kGoldenPart0;
    b[2] = 0;
    expect_error(decode_centroid_frame(b), ErrorCode::kFieldOutOfRange, "CentroidFrame.part_count", 2);
    CentroidFrame f = golden_part0();
    f.part_count = 0;
    Bytes out(64);
    expect_error(encode(f, out), ErrorCode::kFieldOutOfRange, "CentroidFrame.part_count", 2);
}

TEST(HidCentroidFrame, PartIndexAtOrPastCountRefused) {
    Bytes b = kGoldenPart1;  // part 1 of 2: the last valid index
    ASSERT_TRUE(decode_centroid_frame(b).ok());
    b[1] = 2;  // == part_count
    expect_error(decode_centroid_frame(b), ErrorCode::kInconsistent, "CentroidFrame.part_index", 1);
    b[1] = 0xFF;
    expect_error(decode_centroid_frame(b), ErrorCode::kInconsistent, "CentroidFrame.part_index", 1);
    CentroidFrame f = golden_part0();
    f.part_index = 2;
    Bytes out(64);
    expect_error(encode(f, out), ErrorCode::kInconsistent, "CentroidFrame.part_index", 1);
}

TEST(HidCentroidFrame, SpotCountAboveCapacityRefused) {
    // 2 spots is the 64-byte maximum; 3 is refused even when total agrees.
    Bytes b = kGoldenPart0;
    b[2] = 1;  // part_count 1
    b[3] = 3;  // 3 spots
    expect_error(decode_centroid_frame(b), ErrorCode::kInconsistent, "CentroidFrame.spot_count", 3);
    CentroidFrame f = golden_part0();
    f.part_count = 1;
    f.spot_count = 3;
    Bytes out(64);
    expect_error(encode(f, out), ErrorCode::kInconsistent, "CentroidFrame.spot_count", 3);

    // 71 is the 1024-byte maximum; 72 is refused (checked before any record is read).
    CentroidFrame big;
    big.total_spots = 71;
    big.spot_count = 71;
    Bytes hs(1024);
    EXPECT_TRUE(encode(big, hs).ok());
    EXPECT_TRUE(decode_centroid_frame(hs).ok());
    big.total_spots = 72;
    big.spot_count = 72;
    expect_error(encode(big, hs), ErrorCode::kInconsistent, "CentroidFrame.spot_count", 3);
    Bytes hs_bad = report({0x01, 0x00, 0x01, 72}, 1024);
    hs_bad[24] = 72;
    expect_error(decode_centroid_frame(hs_bad), ErrorCode::kInconsistent, "CentroidFrame.spot_count", 3);
    hs_bad[3] = 0xFF;
    expect_error(decode_centroid_frame(hs_bad), ErrorCode::kInconsistent, "CentroidFrame.spot_count", 3);
}

TEST(HidCentroidFrame, SplitMustBeCanonical) {
    // Part 0 of a 3-spot frame must carry 2 spots at 64 bytes, not 1.
    Bytes b = kGoldenPart0;
    b[3] = 1;
    expect_error(decode_centroid_frame(b), ErrorCode::kInconsistent, "CentroidFrame.spot_count", 3);
    // part_count must be ceil(total / 2): 3 parts for 3 spots is refused.
    b = kGoldenPart0;
    b[2] = 3;
    expect_error(decode_centroid_frame(b), ErrorCode::kInconsistent, "CentroidFrame.part_count", 2);
    // total_spots 5 needs 3 parts, not 2.
    b = kGoldenPart0;
    b[24] = 5;
    expect_error(decode_centroid_frame(b), ErrorCode::kInconsistent, "CentroidFrame.part_count", 2);
    // total 4: part 0 of 2 still has 2 spots, so this one is fine.
    b = kGoldenPart0;
    b[24] = 4;
    EXPECT_TRUE(decode_centroid_frame(b).ok());
}

TEST(HidCentroidFrame, MaximumFrameSize) {
    // 510 spots = 255 parts at 64 bytes; 511 needs 256 parts: impossible.
    CentroidFrame f;
    f.total_spots = 510;
    f.part_count = 255;
    f.part_index = 254;
    f.spot_count = 2;
    Bytes out(64);
    EXPECT_TRUE(encode(f, out).ok());
    f.total_spots = 511;
    expect_error(encode(f, out), ErrorCode::kInconsistent, "CentroidFrame.part_count", 2);
    // Highest total_spots at 1024 bytes: 65535 needs 924 parts, refused.
    f.total_spots = 0xFFFF;
    Bytes hs(1024);
    expect_error(encode(f, hs), ErrorCode::kInconsistent, "CentroidFrame.part_count", 2);
}

TEST(HidCentroidFrame, ReservedFlagBitsRefused) {
    for (int bit = 4; bit < 8; ++bit) {
        Bytes b = kGoldenPart0;
        b[26 + 2] = static_cast<std::uint8_t>(b[26 + 2] | (1 << bit));
        expect_error(decode_centroid_frame(b), ErrorCode::kBadMagic, "SpotRecord.flags", 28);
        b = kGoldenPart0;
        b[40 + 2] = static_cast<std::uint8_t>(b[40 + 2] | (1 << bit));
        expect_error(decode_centroid_frame(b), ErrorCode::kBadMagic, "SpotRecord.flags", 42);
    }
}

TEST(HidCentroidFrame, EveryStateAndFlagDecodes) {
    for (std::uint8_t flags = 0; flags < 16; ++flags) {
        Bytes b = kGoldenPart0;
        b[28] = flags;
        auto d = decode_centroid_frame(b);
        ASSERT_TRUE(d.ok());
        EXPECT_EQ(static_cast<std::uint8_t>(d->spots[0].state), flags & 3);
        EXPECT_EQ(d->spots[0].merged, (flags & 4) != 0);
        EXPECT_EQ(d->spots[0].near_edge, (flags & 8) != 0);
        EXPECT_EQ(encoded(*d, 64), b);
    }
}

TEST(HidCentroidFrame, NonZeroPaddingRefused) {
    for (std::size_t at : {std::size_t{54}, std::size_t{63}}) {
        Bytes b = kGoldenPart0;
        b[at] = 1;
        expect_error(decode_centroid_frame(b), ErrorCode::kBadMagic, "CentroidFrame.padding", at);
    }
    // An unused record slot is padding too: part 1 has one spot, so bytes 40.. are padding.
    Bytes b = kGoldenPart1;
    b[40] = 0x80;
    expect_error(decode_centroid_frame(b), ErrorCode::kBadMagic, "CentroidFrame.padding", 40);
    Bytes hs = kGoldenHighSpeed;
    hs[1023] = 1;
    expect_error(decode_centroid_frame(hs), ErrorCode::kBadMagic, "CentroidFrame.padding", 1023);
}

TEST(HidCentroidFrame, CoordinateBoundsAtTheEncoder) {
    Bytes out(64);
    CentroidFrame f = golden_part0();
    f.spots[0].x_q10_px = kCoordMaxQ10 + 1;
    expect_error(encode(f, out), ErrorCode::kFieldOutOfRange, "SpotRecord.x", 26 + 4);
    f.spots[0].x_q10_px = kCoordMinQ10 - 1;
    expect_error(encode(f, out), ErrorCode::kFieldOutOfRange, "SpotRecord.x", 26 + 4);
    f.spots[0].x_q10_px = 0;
    f.spots[1].y_q10_px = kCoordMaxQ10 + 1;
    expect_error(encode(f, out), ErrorCode::kFieldOutOfRange, "SpotRecord.y", 40 + 7);
    f.spots[1].y_q10_px = kCoordMinQ10 - 1;
    expect_error(encode(f, out), ErrorCode::kFieldOutOfRange, "SpotRecord.y", 40 + 7);
    f.spots[1].y_q10_px = std::numeric_limits<std::int32_t>::min();
    expect_error(encode(f, out), ErrorCode::kFieldOutOfRange, "SpotRecord.y", 40 + 7);
}

TEST(HidCentroidFrame, StateOutsideEnumRefusedAtTheEncoder) {
    Bytes out(64);
    CentroidFrame f = golden_part0();
    f.spots[1].state = static_cast<SpotState>(4);
    expect_error(encode(f, out), ErrorCode::kFieldOutOfRange, "SpotRecord.state", 40 + 2);
}

TEST(HidCentroidFrame, PixelToQ10Conversion) {
    EXPECT_EQ(*px_to_q10(-8192.0), kCoordMinQ10);
    EXPECT_EQ(*px_to_q10(8192.0 - 1.0 / 1024.0), kCoordMaxQ10);
    EXPECT_EQ(*px_to_q10(0.0), 0);
    EXPECT_EQ(*px_to_q10(1.5), 1536);
    EXPECT_EQ(*px_to_q10(-2.0), -2048);
    // Rounds to nearest: 0.4 quantum down, 0.6 quantum up (both signs).
    EXPECT_EQ(*px_to_q10(0.4 / 1024.0), 0);
    EXPECT_EQ(*px_to_q10(0.6 / 1024.0), 1);
    EXPECT_EQ(*px_to_q10(-0.6 / 1024.0), -1);
    expect_error(px_to_q10(8192.0, "SpotRecord.x"), ErrorCode::kFieldOutOfRange, "SpotRecord.x");
    // Just below 8192 but rounding up to 8192: refused, not clamped.
    expect_error(px_to_q10(8192.0 - 0.3 / 1024.0), ErrorCode::kFieldOutOfRange, "coordinate");
    expect_error(px_to_q10(-8192.0 - 0.6 / 1024.0), ErrorCode::kFieldOutOfRange, "coordinate");
    EXPECT_EQ(*px_to_q10(-8192.0 - 0.4 / 1024.0), kCoordMinQ10);
    expect_error(px_to_q10(std::numeric_limits<double>::quiet_NaN()), ErrorCode::kFieldOutOfRange,
                 "coordinate");
    expect_error(px_to_q10(std::numeric_limits<double>::infinity()), ErrorCode::kFieldOutOfRange,
                 "coordinate");
    expect_error(px_to_q10(-std::numeric_limits<double>::infinity()), ErrorCode::kFieldOutOfRange,
                 "coordinate");
    expect_error(px_to_q10(1e300), ErrorCode::kFieldOutOfRange, "coordinate");
    EXPECT_DOUBLE_EQ(q10_to_px(kCoordMinQ10), -8192.0);
    EXPECT_DOUBLE_EQ(q10_to_px(kCoordMaxQ10), 8192.0 - 1.0 / 1024.0);
}

TEST(HidCentroidFrame, RmsRadiusQuality) {
    EXPECT_EQ(*rms_radius_px_to_q4(0.0), 0);
    EXPECT_EQ(*rms_radius_px_to_q4(2.0), 0x20);
    EXPECT_EQ(*rms_radius_px_to_q4(255.0 / 16.0), 255);
    EXPECT_EQ(*rms_radius_px_to_q4(100.0), 255);  // documented saturation
    EXPECT_EQ(*rms_radius_px_to_q4(std::numeric_limits<double>::infinity()), 255);
    expect_error(rms_radius_px_to_q4(-0.1), ErrorCode::kFieldOutOfRange, "SpotRecord.rms_radius");
    expect_error(rms_radius_px_to_q4(std::numeric_limits<double>::quiet_NaN()), ErrorCode::kFieldOutOfRange,
                 "SpotRecord.rms_radius");
    EXPECT_DOUBLE_EQ(q4_to_rms_radius_px(0x20), 2.0);
    EXPECT_DOUBLE_EQ(q4_to_rms_radius_px(255), 15.9375);
}

TEST(HidCentroidFrame, MakeFramePartSplitsCanonically) {
    std::vector<SpotRecord> spots(5);
    for (std::size_t i = 0; i < spots.size(); ++i) spots[i].id = static_cast<std::uint16_t>(100 + i);
    const FrameHeader h{1, 2, 3, 4, 5};
    // 64 bytes: 2 + 2 + 1.
    const std::size_t expected_counts[] = {2, 2, 1};
    for (std::size_t p = 0; p < 3; ++p) {
        auto part = make_frame_part(h, spots, p, ReportSize::kFullSpeed);
        ASSERT_TRUE(part.ok());
        EXPECT_EQ(part->part_index, p);
        EXPECT_EQ(part->part_count, 3);
        EXPECT_EQ(part->total_spots, 5);
        EXPECT_EQ(part->spot_count, expected_counts[p]);
        EXPECT_EQ(part->spots[0].id, 100 + 2 * p);
        EXPECT_EQ(part->frame, h);
        Bytes out(64);
        EXPECT_TRUE(encode(*part, out).ok());
    }
    expect_error(make_frame_part(h, spots, 3, ReportSize::kFullSpeed), ErrorCode::kInconsistent,
                 "CentroidFrame.part_index");
    // 1024 bytes: one part.
    auto one = make_frame_part(h, spots, 0, ReportSize::kHighSpeed);
    ASSERT_TRUE(one.ok());
    EXPECT_EQ(one->part_count, 1);
    EXPECT_EQ(one->spot_count, 5);
    // Too many spots for 255 parts.
    std::vector<SpotRecord> many(511);
    expect_error(make_frame_part(h, many, 0, ReportSize::kFullSpeed), ErrorCode::kFieldOutOfRange,
                 "CentroidFrame.total_spots");
    std::vector<SpotRecord> max(510);
    EXPECT_TRUE(make_frame_part(h, max, 254, ReportSize::kFullSpeed).ok());
    // An empty frame is part 0 of 1.
    auto empty = make_frame_part(h, {}, 0, ReportSize::kFullSpeed);
    ASSERT_TRUE(empty.ok());
    EXPECT_EQ(empty->part_count, 1);
    EXPECT_EQ(empty->spot_count, 0);
}

TEST(HidCentroidFrame, EqualityIgnoresUnusedSlots) {
    CentroidFrame a = golden_part0();
    CentroidFrame b = a;
    b.spots[5].id = 99;  // beyond spot_count
    EXPECT_EQ(a, b);
    b.spots[1].id = 99;
    EXPECT_NE(a, b);
}

}  // namespace
}  // namespace emask::protocol::hid
