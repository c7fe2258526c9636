// CanFrame is layout-compatible with Linux struct can_frame; the library never
// includes kernel headers, so this test is where the two meet.
#include <gtest/gtest.h>
#include <linux/can.h>

#include <bit>
#include <cstddef>
#include <cstring>
#include <type_traits>

#include "emask/protocol/canopen/frame.hpp"
#include "test_util.hpp"

namespace emask::protocol::canopen {
namespace {

using test::fails_with;

static_assert(sizeof(CanFrame) == sizeof(struct can_frame));
static_assert(sizeof(CanFrame) == 16);
static_assert(alignof(CanFrame) == alignof(struct can_frame));
static_assert(offsetof(CanFrame, can_id) == offsetof(struct can_frame, can_id));
static_assert(offsetof(CanFrame, len) == offsetof(struct can_frame, len));
static_assert(offsetof(CanFrame, pad) == offsetof(struct can_frame, __pad));
static_assert(offsetof(CanFrame, res0) == offsetof(struct can_frame, __res0));
static_assert(offsetof(CanFrame, len8_dlc) == offsetof(struct can_frame, len8_dlc));
static_assert(offsetof(CanFrame, data) == offsetof(struct can_frame, data));
static_assert(offsetof(CanFrame, data) == kCanDataOffset);
static_assert(sizeof(CanFrame::data) == sizeof(can_frame::data));
static_assert(std::is_standard_layout_v<CanFrame>);
static_assert(std::is_trivially_copyable_v<CanFrame>);
static_assert(kCanEffFlag == CAN_EFF_FLAG);
static_assert(kCanRtrFlag == CAN_RTR_FLAG);
static_assert(kCanErrFlag == CAN_ERR_FLAG);
static_assert(kCanSffMask == CAN_SFF_MASK);
static_assert(kCanMaxDataLength == CAN_MAX_DLEN);

TEST(canopen_CanFrame, BytesCopyBothWaysWithLinuxCanFrame) {
    struct can_frame k {};
    k.can_id = 0x585;
    k.len = 8;
    k.len8_dlc = 0;
    for (int i = 0; i < 8; ++i) k.data[i] = static_cast<__u8>(0xA0 + i);
    // Trivially copyable with the same size: a bit_cast (or read() into it) is exact.
    const auto f = std::bit_cast<CanFrame>(k);
    EXPECT_EQ(f.can_id, 0x585U);
    EXPECT_EQ(f.len, 8);
    EXPECT_EQ(f.data[0], 0xA0);
    EXPECT_EQ(f.data[7], 0xA7);
    const auto back = std::bit_cast<struct can_frame>(f);
    EXPECT_EQ(std::memcmp(&back, &k, sizeof k), 0);
}

TEST(canopen_CanFrame, MakeFrameBounds) {
    const std::uint8_t eight[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    const std::uint8_t nine[9] = {};
    auto max_id = make_frame(0x7FF, eight);
    ASSERT_TRUE(max_id.ok());
    EXPECT_EQ(*max_id, test::frame(0x7FF, {1, 2, 3, 4, 5, 6, 7, 8}));
    auto empty = make_frame(0x000, {});
    ASSERT_TRUE(empty.ok());
    EXPECT_EQ(empty->len, 0);
    EXPECT_TRUE(fails_with(make_frame(0x800, eight), ErrorCode::kFieldOutOfRange, "CanFrame.can_id"));
    EXPECT_TRUE(fails_with(make_frame(0x100, nine), ErrorCode::kWrongLength, "CanFrame.len"));
}

TEST(canopen_CanFrame, CheckFrameRejectsFlagsAndLongFrames) {
    auto ok = check_frame(test::frame(0x7FF, {}));
    ASSERT_TRUE(ok.ok());
    EXPECT_EQ(*ok, 0x7FF);
    EXPECT_TRUE(check_frame(test::frame(0x000, {1, 2, 3, 4, 5, 6, 7, 8})).ok());
    EXPECT_TRUE(fails_with(check_frame(test::frame(0x185 | kCanEffFlag, {})), ErrorCode::kFieldOutOfRange,
                           "CanFrame.can_id.eff"));
    EXPECT_TRUE(fails_with(check_frame(test::frame(0x185 | kCanRtrFlag, {})), ErrorCode::kFieldOutOfRange,
                           "CanFrame.can_id.rtr"));
    EXPECT_TRUE(fails_with(check_frame(test::frame(kCanErrFlag | 0x40, {0, 0, 0, 0, 0, 0, 0, 0})),
                           ErrorCode::kFieldOutOfRange, "CanFrame.can_id.err"));
    EXPECT_TRUE(
        fails_with(check_frame(test::frame(0x800, {})), ErrorCode::kFieldOutOfRange, "CanFrame.can_id"));
    CanFrame nine = test::frame(0x185, {1, 2, 3, 4, 5, 6, 7, 8});
    nine.len = 9;
    EXPECT_TRUE(fails_with(check_frame(nine), ErrorCode::kWrongLength, "CanFrame.len"));
    EXPECT_EQ(check_frame(nine).error().offset, kCanLenOffset);
    EXPECT_EQ(nine.payload().size(), 8U) << "payload() never exceeds the data array";
    EXPECT_TRUE(
        fails_with(check_frame(test::frame(0x185, {1, 2}), 3, "X.len"), ErrorCode::kWrongLength, "X.len"));
    EXPECT_TRUE(check_frame(test::frame(0x185, {1, 2, 3}), 3, "X.len").ok());
}

TEST(canopen_CanFrame, DecodersIgnorePaddingAndRawDlc) {
    CanFrame f = test::frame(0x705, {0x05});
    f.pad = 0xAA;
    f.res0 = 0x55;
    f.len8_dlc = 0x0F;
    EXPECT_TRUE(check_frame(f).ok());
}

}  // namespace
}  // namespace emask::protocol::canopen
