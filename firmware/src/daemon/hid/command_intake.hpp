// What the HID service does with one received Command report, as a pure
// function so it is tested without a thread: either a decoded Command for the
// control loop, or the Reply the service sends itself (docs/protocol.md §1.6):
//   - opcode byte outside the table           -> kUnknownOpcode
//   - anything else that does not decode      -> kMalformed
// Both echo request_id (bytes 1-2, little-endian) and the opcode byte (byte 3)
// exactly as received, whatever they hold.
#pragma once

#include <cstdint>
#include <variant>

#include "emask/protocol/bytes.hpp"
#include "emask/protocol/error.hpp"
#include "emask/protocol/hid/command.hpp"
#include "emask/protocol/hid/reply.hpp"

namespace emask::firmware::daemon {

struct RefusedCommand {
    protocol::hid::Reply reply;   // the service's own answer
    protocol::DecodeError error;  // why it did not decode (for the log)
};

using CommandIntake = std::variant<protocol::hid::Command, RefusedCommand>;

// `report` is what the endpoint received (any length; bytes past the end read as 0).
CommandIntake take_command(protocol::ByteSpan report) noexcept;

// An empty-payload Reply echoing request_id and the raw opcode byte.
protocol::hid::Reply make_service_reply(std::uint16_t request_id, std::uint8_t opcode_byte,
                                        protocol::hid::ResultCode result) noexcept;

// The reply for a command the control loop cannot take now (queue full).
protocol::hid::Reply make_busy_reply(const protocol::hid::Command& command) noexcept;

}  // namespace emask::firmware::daemon
