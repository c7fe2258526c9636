// Command opcodes (byte 3 of every Command and echoed in byte 3 of every
// Reply). Values are fixed by docs/protocol.md §1.8; 0x00 is never valid so
// that a zero-filled report is not a command.
#pragma once

#include <cstdint>

namespace emask::protocol::hid {

enum class Opcode : std::uint8_t {
    kGetInfo = 0x01,
    kGetStatus = 0x02,
    kStartScan = 0x03,
    kStartTracking = 0x04,
    kSetSpots = 0x05,
    kStop = 0x06,
    kSetLight = 0x07,
    kListSessions = 0x08,
    kFetchBlob = 0x09,
    kDeleteSession = 0x0A,
    kClearFault = 0x0B,
};
inline constexpr std::uint8_t kFirstOpcode = 0x01;
inline constexpr std::uint8_t kLastOpcode = 0x0B;

constexpr bool is_known_opcode(std::uint8_t value) noexcept {
    return value >= kFirstOpcode && value <= kLastOpcode;
}

// "get-info", "start-scan", ... or "unknown".
const char* to_string(Opcode opcode) noexcept;

}  // namespace emask::protocol::hid
