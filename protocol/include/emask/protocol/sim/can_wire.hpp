// The records on a simcan socket after the Hello/Welcome handshake
// (docs/sim/can.md "Socket records").
//
// Every record is one SOCK_SEQPACKET message of exactly 32 bytes, in both
// directions:
//
//   offset  size  field
//    0       16   the frame, in the layout of Linux `struct can_frame`:
//                   0  can_id   u32 LE (CAN_EFF_FLAG / CAN_RTR_FLAG allowed;
//                                       CAN_ERR_FLAG is refused: the hub
//                                       models no error frames)
//                   4  len      u8, 0..8
//                   5  __pad, 6 __res0, 7 len8_dlc: written 0, ignored
//                   8  data[8]  carried unchanged (senders zero the unused ones)
//   16       8    timestamp_us  u64 LE, CLOCK_MONOTONIC µs: when the frame was
//                 on the bus, set by the hub (a participant writes 0)
//   24       4    flags         u32 LE, bit 0 = kOwn: the echo of a frame this
//                 participant sent; the other bits are 0
//   28       4    rx_dropped    u32 LE: how many frames the hub has discarded
//                 for this participant so far because its socket buffer was
//                 full (cumulative, like SO_RXQ_OVFL; a participant writes 0)
//
// The frame is little-endian on the wire whatever the host, so a record is
// the same bytes on every machine (on x86-64 and arm64 it is also the
// in-memory struct can_frame).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "emask/protocol/canopen/frame.hpp"
#include "emask/protocol/error.hpp"

namespace emask::protocol::sim {

inline constexpr std::size_t kCanRecordBytes = 32;
inline constexpr std::size_t kCanRecordTimestampOffset = 16;
inline constexpr std::size_t kCanRecordFlagsOffset = 24;
inline constexpr std::size_t kCanRecordDroppedOffset = 28;

namespace can_record_flag {
inline constexpr std::uint32_t kOwn = 0x1;  // echo of the receiver's own frame
inline constexpr std::uint32_t kAll = kOwn;
}  // namespace can_record_flag

struct CanRecord {
    canopen::CanFrame frame{};
    std::uint64_t timestamp_us = 0;  // CLOCK_MONOTONIC µs, bus time (hub -> participant)
    std::uint32_t flags = 0;         // can_record_flag bits
    std::uint32_t rx_dropped = 0;    // cumulative frames lost for this participant (hub -> participant)

    bool own() const noexcept { return (flags & can_record_flag::kOwn) != 0; }
    friend bool operator==(const CanRecord&, const CanRecord&) = default;
};

// The 32 bytes of `record`; the frame's __pad, __res0 and len8_dlc are
// written as 0. Never fails (a record that decode would refuse is still
// encoded as given, so tests can build bad input with it).
std::array<std::uint8_t, kCanRecordBytes> encode_can_record(const CanRecord& record) noexcept;

// Errors, each naming the field and its offset:
//   kWrongLength     "CanRecord"                 not exactly 32 bytes;
//   kFieldOutOfRange "CanRecord.frame.can_id.err" (0)  CAN_ERR_FLAG set;
//   kFieldOutOfRange "CanRecord.frame.can_id"    (0)  bits 11..28 set in an
//                                                     11-bit (non-EFF) frame;
//   kFieldOutOfRange "CanRecord.frame.len"       (4)  len > 8;
//   kFieldOutOfRange "CanRecord.flags"           (24) an undefined flag bit.
Result<CanRecord> decode_can_record(std::span<const std::uint8_t> bytes) noexcept;

}  // namespace emask::protocol::sim
