// CAN frame as CANopen sees it: an 11-bit identifier, a length and up to eight
// data bytes.
//
// CanFrame is layout-compatible with Linux `struct can_frame` (16 bytes, data
// 8-byte aligned at offset 8) so a driver can read()/write() it on a raw
// SocketCAN socket without copying, yet this library never includes kernel
// headers (tests/protocol/canopen/can_frame_layout_test.cpp proves the layout).
//
// Error offsets: every DecodeError from a CANopen decoder gives the offset in
// this 16-byte layout: 0 = can_id, 4 = len, kCanDataOffset + i = data[i].
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "emask/protocol/bytes.hpp"
#include "emask/protocol/error.hpp"

namespace emask::protocol::canopen {

// can_id flag bits, numerically identical to CAN_EFF_FLAG, CAN_RTR_FLAG and
// CAN_ERR_FLAG in <linux/can.h>.
inline constexpr std::uint32_t kCanEffFlag = 0x80000000U;  // 29-bit extended frame
inline constexpr std::uint32_t kCanRtrFlag = 0x40000000U;  // remote transmission request
inline constexpr std::uint32_t kCanErrFlag = 0x20000000U;  // error frame (SocketCAN pseudo frame)
inline constexpr std::uint32_t kCanSffMask = 0x000007FFU;  // 11-bit standard identifier

inline constexpr std::size_t kCanMaxDataLength = 8;
inline constexpr std::size_t kCanIdOffset = 0;
inline constexpr std::size_t kCanLenOffset = 4;
inline constexpr std::size_t kCanDataOffset = 8;

struct alignas(8) CanFrame {
    std::uint32_t can_id = 0;   // 11-bit id; flag bits must be 0 for CANopen
    std::uint8_t len = 0;       // data length 0..8 (`len`/`can_dlc` in Linux)
    std::uint8_t pad = 0;       // `__pad`: written 0, ignored on decode
    std::uint8_t res0 = 0;      // `__res0`: written 0, ignored on decode
    std::uint8_t len8_dlc = 0;  // raw DLC 9..15 for len 8 frames: written 0, ignored
    alignas(8) std::array<std::uint8_t, kCanMaxDataLength> data{};

    // The first min(len, 8) data bytes.
    ByteSpan payload() const noexcept {
        return {data.data(), len <= kCanMaxDataLength ? len : kCanMaxDataLength};
    }

    friend bool operator==(const CanFrame&, const CanFrame&) = default;
};

static_assert(sizeof(CanFrame) == 16);
static_assert(alignof(CanFrame) == 8);

// Builds a CANopen data frame (no flags, unused bytes and padding zero).
// Errors: kFieldOutOfRange "CanFrame.can_id" if id > 0x7FF;
//         kWrongLength "CanFrame.len" if payload has more than 8 bytes.
Result<CanFrame> make_frame(std::uint32_t id, ByteSpan payload) noexcept;

// Checks that a received frame can carry a CANopen message and returns its
// 11-bit identifier. Errors (all naming the offending field):
//   kFieldOutOfRange "CanFrame.can_id.eff" / ".rtr" / ".err"  a flag bit is set;
//   kFieldOutOfRange "CanFrame.can_id"   bits 11..28 set in a standard frame;
//   kWrongLength     "CanFrame.len"      len > 8.
Result<std::uint16_t> check_frame(const CanFrame& frame) noexcept;

// check_frame() plus an exact data length; `len_field` names the message in
// the kWrongLength error (e.g. "Nmt.len").
Result<std::uint16_t> check_frame(const CanFrame& frame, std::size_t expected_len,
                                  const char* len_field) noexcept;

}  // namespace emask::protocol::canopen
