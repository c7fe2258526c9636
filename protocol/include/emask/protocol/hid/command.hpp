// Command (Report ID 0x10, output): one request from the host. Every command
// fits a 64-byte report; set-spots carries more seed records in a 1024-byte
// report. The device answers every command with one Reply (several parts for
// list-sessions). Layout and argument ranges: docs/protocol.md §1.8.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <variant>

#include "emask/protocol/bytes.hpp"
#include "emask/protocol/error.hpp"
#include "emask/protocol/hid/capacity.hpp"
#include "emask/protocol/hid/coordinates.hpp"
#include "emask/protocol/hid/fixed_string.hpp"
#include "emask/protocol/hid/opcode.hpp"

namespace emask::protocol::hid {

struct GetInfo {
    static constexpr Opcode kOpcode = Opcode::kGetInfo;
    friend bool operator==(const GetInfo&, const GetInfo&) = default;
};

struct GetStatus {
    static constexpr Opcode kOpcode = Opcode::kGetStatus;
    friend bool operator==(const GetStatus&, const GetStatus&) = default;
};

// start-scan option bits.
namespace scan_option {
inline constexpr std::uint16_t kHomeFirst = 1U << 0;      // home the turntable before the first column
inline constexpr std::uint16_t kPhotoStills = 1U << 1;    // one photo-light still per column
inline constexpr std::uint16_t kKeepRawFrames = 1U << 2;  // store raw line-light frames in the session
inline constexpr std::uint16_t kAll = (1U << 3) - 1;
}  // namespace scan_option

struct StartScan {
    static constexpr Opcode kOpcode = Opcode::kStartScan;
    std::uint16_t columns = 1;                // panorama columns, >= 1
    std::uint32_t spin_speed_mdeg_per_s = 1;  // turntable speed, >= 1
    std::uint16_t options = 0;                // scan_option::* bits, reserved bits zero
    friend bool operator==(const StartScan&, const StartScan&) = default;
};

enum class SeedMode : std::uint8_t {
    kAuto = 0,    // detect up to max_spots spots in the first frames
    kListed = 1,  // use the seeds sent by set-spots; max_spots must equal their total
};

struct StartTracking {
    static constexpr Opcode kOpcode = Opcode::kStartTracking;
    std::uint16_t frame_rate_hz = 1;    // >= 1
    std::uint32_t exposure_us = 1;      // >= 1
    std::uint16_t spot_size_q4_px = 1;  // expected spot diameter, 1/16 px, >= 1
    SeedMode seed_mode = SeedMode::kAuto;
    std::uint16_t max_spots = 1;  // >= 1
    friend bool operator==(const StartTracking&, const StartTracking&) = default;
};

struct SeedSpot {
    std::uint16_t id = 0;
    std::int32_t x_q10_px = 0;  // 1/1024 px, 24-bit signed, as in SpotRecord
    std::int32_t y_q10_px = 0;
    friend bool operator==(const SeedSpot&, const SeedSpot&) = default;
};

// Seeds for SeedMode::kListed, sent in as many commands as needed: this one
// carries seeds [first_index, first_index + count) of `total`. total == 0
// (with first_index == count == 0) clears the list.
struct SetSpots {
    static constexpr Opcode kOpcode = Opcode::kSetSpots;
    std::uint16_t first_index = 0;
    std::uint16_t total = 0;
    std::uint8_t count = 0;  // <= seeds_per_command(size); >= 1 unless total == 0
    std::array<SeedSpot, kMaxSeedsPerCommand> seeds{};

    std::span<const SeedSpot> used_seeds() const noexcept { return {seeds.data(), count}; }
};
bool operator==(const SetSpots& a, const SetSpots& b) noexcept;

struct Stop {
    static constexpr Opcode kOpcode = Opcode::kStop;
    friend bool operator==(const Stop&, const Stop&) = default;
};

enum class LightChannel : std::uint8_t { kCoax = 0, kPhoto = 1, kLine = 2 };
enum class StrobeMode : std::uint8_t {
    kNone = 0,        // steady while enabled, not synchronised to the camera
    kStrobe = 1,      // one pulse of strobe_width_us at the start of every exposure
    kContinuous = 2,  // on for the whole exposure of every frame, off in between
};

struct SetLight {
    static constexpr Opcode kOpcode = Opcode::kSetLight;
    LightChannel channel = LightChannel::kCoax;
    bool enable = false;
    std::uint16_t intensity_permille = 0;  // 0..1000
    StrobeMode strobe_mode = StrobeMode::kNone;
    std::uint32_t strobe_width_us = 0;  // >= 1 in kStrobe mode, 0 otherwise
    friend bool operator==(const SetLight&, const SetLight&) = default;
};

struct ListSessions {
    static constexpr Opcode kOpcode = Opcode::kListSessions;
    std::uint16_t start_index = 0;  // first session to list (0 = newest)
    friend bool operator==(const ListSessions&, const ListSessions&) = default;
};

// Blob names: 1..32 chars of [A-Za-z0-9._-], not starting with '.', so that a
// name can never leave the session directory.
inline constexpr std::size_t kMaxBlobNameChars = 32;
using BlobName = FixedString<kMaxBlobNameChars>;
bool is_valid_blob_name(std::string_view name) noexcept;

struct FetchBlob {
    static constexpr Opcode kOpcode = Opcode::kFetchBlob;
    std::uint32_t session_id = 1;  // != 0
    std::uint32_t offset = 0;      // first byte to send (resume point)
    BlobName name;                 // e.g. "panorama.png"
    friend bool operator==(const FetchBlob&, const FetchBlob&) = default;
};

struct DeleteSession {
    static constexpr Opcode kOpcode = Opcode::kDeleteSession;
    std::uint32_t session_id = 1;  // != 0
    friend bool operator==(const DeleteSession&, const DeleteSession&) = default;
};

struct ClearFault {
    static constexpr Opcode kOpcode = Opcode::kClearFault;
    std::uint32_t mask = 0;  // fault::* bits to clear, reserved bits zero
    friend bool operator==(const ClearFault&, const ClearFault&) = default;
};

// Alternative i has opcode i + 1 (checked in command.cpp).
using CommandArgs = std::variant<GetInfo, GetStatus, StartScan, StartTracking, SetSpots, Stop, SetLight,
                                 ListSessions, FetchBlob, DeleteSession, ClearFault>;

struct Command {
    std::uint16_t request_id = 0;  // chosen by the host, echoed in the Reply
    CommandArgs args;

    friend bool operator==(const Command&, const Command&) = default;
};

Opcode opcode_of(const CommandArgs& args) noexcept;

// Errors (field names "Command.*" or "<Args>.*", offsets into the report):
//   kWrongLength      not exactly 64 or 1024 bytes
//   kUnknownReport    byte 0 is not 0x10
//   kUnknownOpcode    opcode outside 0x01..0x0B
//   kFieldOutOfRange  an argument outside its range (enums, >= 1 fields,
//                     intensity > 1000, session id 0, bad blob name)
//   kInconsistent     set-spots count/first/total disagree, or count exceeds
//                     seeds_per_command(size); strobe width vs strobe mode
//   kBadMagic         reserved option/mask bits, bytes after a blob name's
//                     NUL, or padding after the arguments not zero
Result<Command> decode_command(ByteSpan report);

// Writes exactly report.size() (64 or 1024) bytes. Errors: kWrongLength for
// any other buffer size; the decoder's range, consistency and reserved-bit
// cases for the values given.
Result<std::size_t> encode(const Command& command, MutableByteSpan report);

}  // namespace emask::protocol::hid
