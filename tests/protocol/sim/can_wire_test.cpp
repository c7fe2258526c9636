// simcan socket records (docs/sim/can.md "Socket records"). The golden bytes
// are written by hand from that table.
#include "emask/protocol/sim/can_wire.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>

namespace emask::protocol::sim {
namespace {

// 0x123 [4] DE AD BE EF, on the bus at 0x0102030405060708 µs, own echo, 3 dropped.
constexpr std::array<std::uint8_t, 32> kGolden{
    0x23, 0x01, 0x00, 0x00,                          // can_id 0x123 LE
    0x04, 0x00, 0x00, 0x00,                          // len 4, pad, res0, len8_dlc
    0xDE, 0xAD, 0xBE, 0xEF, 0x00, 0x00, 0x00, 0x00,  // data
    0x08, 0x07, 0x06, 0x05, 0x04, 0x03, 0x02, 0x01,  // timestamp_us LE
    0x01, 0x00, 0x00, 0x00,                          // flags: own
    0x03, 0x00, 0x00, 0x00,                          // rx_dropped 3
};

CanRecord golden_record() {
    CanRecord r;
    r.frame.can_id = 0x123;
    r.frame.len = 4;
    r.frame.data = {0xDE, 0xAD, 0xBE, 0xEF, 0, 0, 0, 0};
    r.timestamp_us = 0x0102030405060708ULL;
    r.flags = can_record_flag::kOwn;
    r.rx_dropped = 3;
    return r;
}

void expect_error(std::span<const std::uint8_t> bytes, ErrorCode code, std::string_view field,
                  std::size_t offset) {
    auto r = decode_can_record(bytes);
    ASSERT_FALSE(r.ok()) << "decoded, expected " << field;
    EXPECT_EQ(r.error().code, code) << r.error().message();
    EXPECT_EQ(std::string_view(r.error().field), field);
    EXPECT_EQ(r.error().offset, offset);
}

TEST(CanWire, EncodesTheGoldenRecord) {
    EXPECT_EQ(encode_can_record(golden_record()), kGolden);
    EXPECT_EQ(kCanRecordBytes, 32u);
}

TEST(CanWire, DecodesTheGoldenRecord) {
    auto r = decode_can_record(kGolden);
    ASSERT_TRUE(r.ok()) << r.error().message();
    EXPECT_EQ(*r, golden_record());
    EXPECT_TRUE(r->own());
}

TEST(CanWire, ExtendedRemoteFrameFromAParticipant) {
    // 29-bit id 0x1F334455 with EFF and RTR, len 0, everything else zero.
    constexpr std::array<std::uint8_t, 32> bytes{0x55, 0x44, 0x33, 0xDF};
    auto r = decode_can_record(bytes);
    ASSERT_TRUE(r.ok()) << r.error().message();
    EXPECT_EQ(r->frame.can_id, 0xDF334455u);  // EFF | RTR | 0x1F334455
    EXPECT_EQ(r->frame.len, 0);
    EXPECT_EQ(r->timestamp_us, 0u);
    EXPECT_FALSE(r->own());
    EXPECT_EQ(encode_can_record(*r), bytes);
}

TEST(CanWire, PaddingBytesAreWrittenZeroAndIgnored) {
    CanRecord rec = golden_record();
    rec.frame.pad = 0xAA;
    rec.frame.res0 = 0xBB;
    rec.frame.len8_dlc = 0xCC;
    EXPECT_EQ(encode_can_record(rec), kGolden);

    auto bytes = kGolden;
    bytes[5] = 0x11;
    bytes[6] = 0x22;
    bytes[7] = 0x0F;
    auto r = decode_can_record(bytes);
    ASSERT_TRUE(r.ok()) << r.error().message();
    EXPECT_EQ(r->frame.pad, 0);
    EXPECT_EQ(r->frame.len8_dlc, 0);
}

TEST(CanWire, RefusesWrongLengths) {
    expect_error(std::span(kGolden.data(), 31), ErrorCode::kWrongLength, "CanRecord", 0);
    std::array<std::uint8_t, 33> longer{};
    expect_error(longer, ErrorCode::kWrongLength, "CanRecord", 0);
    expect_error({}, ErrorCode::kWrongLength, "CanRecord", 0);
    // A bare 16-byte struct can_frame is not a record either.
    expect_error(std::span(kGolden.data(), 16), ErrorCode::kWrongLength, "CanRecord", 0);
}

TEST(CanWire, RefusesLengthAboveEight) {
    auto bytes = kGolden;
    bytes[4] = 9;
    expect_error(bytes, ErrorCode::kFieldOutOfRange, "CanRecord.frame.len", 4);
    bytes[4] = 8;  // the upper bound itself is fine
    EXPECT_TRUE(decode_can_record(bytes).ok());
}

TEST(CanWire, RefusesErrorFramesAndOversizedStandardIds) {
    auto bytes = kGolden;
    bytes[3] = 0x20;  // CAN_ERR_FLAG
    expect_error(bytes, ErrorCode::kFieldOutOfRange, "CanRecord.frame.can_id.err", 0);
    bytes = kGolden;
    bytes[1] = 0x08;  // 0x823: bit 11 set without EFF
    expect_error(bytes, ErrorCode::kFieldOutOfRange, "CanRecord.frame.can_id", 0);
    bytes[1] = 0x07;  // 0x723 fits 11 bits: fine
    EXPECT_TRUE(decode_can_record(bytes).ok());
}

TEST(CanWire, RefusesUndefinedFlags) {
    auto bytes = kGolden;
    bytes[24] = 0x02;
    expect_error(bytes, ErrorCode::kFieldOutOfRange, "CanRecord.flags", 24);
    bytes = kGolden;
    bytes[27] = 0x80;
    expect_error(bytes, ErrorCode::kFieldOutOfRange, "CanRecord.flags", 24);
}

}  // namespace
}  // namespace emask::protocol::sim
