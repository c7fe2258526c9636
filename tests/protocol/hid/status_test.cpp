// Status (docs/protocol.md §1.5).
#include <gtest/gtest.h>

#include <string_view>

#include "emask/protocol/hid/status.hpp"
#include "test_util.hpp"

namespace emask::protocol::hid {
namespace {

using test::Bytes;
using test::encoded;
using test::expect_error;
using test::report;

const std::initializer_list<std::uint8_t> kGoldenHead = {
    0x02,                                            // id
    0x04,                                            // state tracking
    0xF4, 0x01,                                      // progress 500 permille
    0x01, 0x04, 0x00, 0x00,                          // faults: estop | hid_overflow
    0x08, 0x07, 0x06, 0x05, 0x04, 0x03, 0x02, 0x01,  // timestamp 0x0102030405060708 us
    0x2A, 0x00, 0x00, 0x00,                          // session 42
    0xA0, 0x86, 0x01, 0x00,                          // 100000 frames
    0x03, 0x00, 0x00, 0x00,                          // 3 dropped
    0xFF, 0xFF, 0xFF, 0xFF,                          // undelivered: max
};

Status golden() {
    Status s;
    s.state = DaemonState::kTracking;
    s.progress_permille = 500;
    s.fault_bits = fault::kEstop | fault::kHidOverflow;
    s.timestamp_us = 0x0102030405060708ULL;
    s.session_id = 42;
    s.frame_count = 100000;
    s.dropped_frame_count = 3;
    s.undelivered_report_count = 0xFFFFFFFF;
    return s;
}

TEST(HidStatus, GoldenBothWaysAtBothSizes) {
    for (std::size_t n : {std::size_t{64}, std::size_t{1024}}) {
        const Bytes g = report(kGoldenHead, n);
        EXPECT_EQ(encoded(golden(), n), g);
        auto d = decode_status(g);
        ASSERT_TRUE(d.ok()) << d.error().message();
        EXPECT_EQ(*d, golden());
    }
}

TEST(HidStatus, AllZeroIsBootWithNothing) {
    const Bytes g = report({0x02}, 64);
    auto d = decode_status(g);
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(*d, Status{});
    EXPECT_EQ(encoded(Status{}, 64), g);
}

TEST(HidStatus, WrongLengthsAndIdsRefused) {
    for (std::size_t n : test::kBadLengths) {
        Bytes b = report(kGoldenHead, 64);
        b.resize(n, 0);
        expect_error(decode_status(b), ErrorCode::kWrongLength, "Status", n);
        Bytes out(n);
        expect_error(encode(golden(), out), ErrorCode::kWrongLength, "Status", n);
    }
    for (int id : {0x00, 0x01, 0x03, 0x04, 0x10, 0xFF}) {
        Bytes b = report(kGoldenHead, 64);
        b[0] = static_cast<std::uint8_t>(id);
        expect_error(decode_status(b), ErrorCode::kUnknownReport, "Status.report_id", 0);
    }
}

TEST(HidStatus, StateBounds) {
    Bytes b = report(kGoldenHead, 64);
    for (std::uint8_t state = 0; state <= 6; ++state) {
        b[1] = state;
        auto d = decode_status(b);
        ASSERT_TRUE(d.ok());
        EXPECT_EQ(static_cast<std::uint8_t>(d->state), state);
        EXPECT_STRNE(to_string(d->state), "unknown");
    }
    for (int state : {7, 0xFF}) {
        b[1] = static_cast<std::uint8_t>(state);
        expect_error(decode_status(b), ErrorCode::kFieldOutOfRange, "Status.state", 1);
    }
    Status s = golden();
    s.state = static_cast<DaemonState>(7);
    Bytes out(64);
    expect_error(encode(s, out), ErrorCode::kFieldOutOfRange, "Status.state", 1);
}

TEST(HidStatus, ProgressBounds) {
    Bytes b = report(kGoldenHead, 64);
    b[2] = 0x00, b[3] = 0x00;
    EXPECT_EQ(decode_status(b)->progress_permille, 0);
    b[2] = 0xE8, b[3] = 0x03;  // 1000
    EXPECT_EQ(decode_status(b)->progress_permille, 1000);
    b[2] = 0xE9;  // 1001
    expect_error(decode_status(b), ErrorCode::kFieldOutOfRange, "Status.progress_permille", 2);
    b[2] = 0xFF, b[3] = 0xFF;
    expect_error(decode_status(b), ErrorCode::kFieldOutOfRange, "Status.progress_permille", 2);
    Status s = golden();
    s.progress_permille = 1000;
    Bytes out(64);
    EXPECT_TRUE(encode(s, out).ok());
    s.progress_permille = 1001;
    expect_error(encode(s, out), ErrorCode::kFieldOutOfRange, "Status.progress_permille", 2);
}

TEST(HidStatus, FaultBits) {
    Bytes b = report(kGoldenHead, 64);
    b[4] = 0xFF, b[5] = 0x0F, b[6] = 0, b[7] = 0;  // every defined bit
    EXPECT_EQ(decode_status(b)->fault_bits, fault::kAll);
    for (int bit = 12; bit < 32; ++bit) {
        Bytes c = report(kGoldenHead, 64);
        c[4 + bit / 8] = static_cast<std::uint8_t>(c[4 + bit / 8] | (1 << (bit % 8)));
        expect_error(decode_status(c), ErrorCode::kBadMagic, "Status.fault_bits", 4);
    }
    Status s = golden();
    s.fault_bits = 1U << 12;
    Bytes out(64);
    expect_error(encode(s, out), ErrorCode::kBadMagic, "Status.fault_bits", 4);
    EXPECT_EQ(fault::kAll, 0xFFFU);
    EXPECT_EQ(std::string_view(fault_bit_name(0)), "estop");
    EXPECT_EQ(std::string_view(fault_bit_name(10)), "hid_overflow");
    EXPECT_EQ(std::string_view(fault_bit_name(11)), "tracker_overflow");
    EXPECT_EQ(fault_bit_name(12), nullptr);
}

TEST(HidStatus, CountersAtTheirExtremes) {
    Status s;
    s.state = DaemonState::kEstop;
    s.timestamp_us = 0xFFFFFFFFFFFFFFFFULL;
    s.session_id = 0xFFFFFFFF;
    s.frame_count = 0xFFFFFFFF;
    s.dropped_frame_count = 0xFFFFFFFF;
    s.undelivered_report_count = 0;
    const Bytes g =
        report({0x02, 0x06, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF,
                0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF},
               64);
    EXPECT_EQ(encoded(s, 64), g);
    EXPECT_EQ(*decode_status(g), s);
}

TEST(HidStatus, NonZeroPaddingRefused) {
    for (std::size_t at : {std::size_t{32}, std::size_t{40}, std::size_t{63}}) {
        Bytes b = report(kGoldenHead, 64);
        b[at] = 0x01;
        expect_error(decode_status(b), ErrorCode::kBadMagic, "Status.padding", at);
    }
    Bytes b = report(kGoldenHead, 1024);
    b[1023] = 0x80;
    expect_error(decode_status(b), ErrorCode::kBadMagic, "Status.padding", 1023);
}

}  // namespace
}  // namespace emask::protocol::hid
