// Reply (Report ID 0x03, input): the answer to one Command. Typed payloads
// are in reply_payloads.hpp. Layout: docs/protocol.md §1.6.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "emask/protocol/bytes.hpp"
#include "emask/protocol/error.hpp"
#include "emask/protocol/hid/capacity.hpp"
#include "emask/protocol/hid/opcode.hpp"

namespace emask::protocol::hid {

enum class ResultCode : std::uint8_t {
    kOk = 0,
    kBadState = 1,       // not allowed in the current daemon state
    kBadArgument = 2,    // an argument is valid on the wire but not acceptable
    kUnknownOpcode = 3,  // the opcode is not known to this firmware (echoed as received)
    kMalformed = 4,      // the command report could not be decoded (echo fields as received)
    kBusy = 5,           // try again later
    kNotFound = 6,       // no such session or blob
    kStorageError = 7,   // the session storage failed
    kFaultActive = 8,    // refused because a fault is latched
    kLimited = 9,        // accepted, but a value was clamped to a board limit
    kInternalError = 10,
};
inline constexpr std::uint8_t kMaxResultCode = 10;

const char* to_string(ResultCode code) noexcept;

struct Reply {
    std::uint16_t request_id = 0;  // echo of Command.request_id
    // Echo of the command's opcode. Must be a known opcode unless result is
    // kUnknownOpcode or kMalformed, where it is whatever byte was received.
    Opcode opcode = Opcode::kGetInfo;
    ResultCode result = ResultCode::kOk;
    std::uint8_t part_index = 0;       // < part_count
    std::uint8_t part_count = 1;       // >= 1; > 1 only for list-sessions
    std::uint16_t payload_length = 0;  // <= reply_payload_capacity(size)
    std::array<std::uint8_t, kMaxReplyPayloadBytes> payload{};

    ByteSpan payload_bytes() const noexcept { return {payload.data(), payload_length}; }
};

// Compares the header and the first payload_length payload bytes.
bool operator==(const Reply& a, const Reply& b) noexcept;

// Errors (field names "Reply.*", offsets into the report):
//   kWrongLength (not 64/1024), kUnknownReport (byte 0 != 0x03),
//   kFieldOutOfRange (result > 10, part_count == 0),
//   kUnknownOpcode (opcode unknown while result is not unknown-opcode/malformed),
//   kInconsistent (part_index >= part_count, payload_length > capacity),
//   kBadMagic (padding after the payload not zero).
Result<Reply> decode_reply(ByteSpan report);

// Writes exactly report.size() (64 or 1024) bytes. Errors: kWrongLength for
// any other buffer size; the decoder's range and consistency cases.
Result<std::size_t> encode(const Reply& reply, MutableByteSpan report);

}  // namespace emask::protocol::hid
