// Status (Report ID 0x02, input): daemon state, latched faults and counters,
// sent periodically and after every get-status command.
// Layout: docs/protocol.md §1.5.
#pragma once

#include <cstddef>
#include <cstdint>

#include "emask/protocol/bytes.hpp"
#include "emask/protocol/error.hpp"

namespace emask::protocol::hid {

enum class DaemonState : std::uint8_t {
    kBoot = 0,      // starting up, hardware not yet checked
    kIdle = 1,      // ready for commands
    kHoming = 2,    // turntable homing
    kScanning = 3,  // start-scan in progress (progress_permille is meaningful)
    kTracking = 4,  // start-tracking in progress; CentroidFrame reports flow
    kFault = 5,     // a latched fault stops operation until clear-fault
    kEstop = 6,     // emergency stop asserted
};
inline constexpr std::uint8_t kMaxDaemonState = 6;

const char* to_string(DaemonState state) noexcept;

// Latched fault bits (Status.fault_bits, ClearFault.mask). A bit stays set
// until clear-fault clears it and its cause is gone.
namespace fault {
inline constexpr std::uint32_t kEstop = 1U << 0;             // emergency stop input asserted
inline constexpr std::uint32_t kDriveFault = 1U << 1;        // turntable drive in CiA 402 Fault
inline constexpr std::uint32_t kDriveHeartbeat = 1U << 2;    // drive heartbeat missed (CANopen)
inline constexpr std::uint32_t kLightFault = 1U << 3;        // light controller reported a fault
inline constexpr std::uint32_t kLightOvertemp = 1U << 4;     // light controller over temperature
inline constexpr std::uint32_t kLightTimeout = 1U << 5;      // light controller did not answer (Modbus)
inline constexpr std::uint32_t kCameraFault = 1U << 6;       // camera could not be opened or configured
inline constexpr std::uint32_t kCameraStall = 1U << 7;       // camera stopped delivering frames
inline constexpr std::uint32_t kStorageFault = 1U << 8;      // session storage full or failing
inline constexpr std::uint32_t kConfigFault = 1U << 9;       // board config invalid
inline constexpr std::uint32_t kHidOverflow = 1U << 10;      // reports dropped: host not polling
inline constexpr std::uint32_t kTrackerOverflow = 1U << 11;  // more spots than the tracker capacity
inline constexpr std::uint32_t kAll = (1U << 12) - 1;        // every defined bit; the rest are reserved
}  // namespace fault

// Name of one fault bit ("estop", "drive_fault", ...) or nullptr if reserved.
const char* fault_bit_name(unsigned bit) noexcept;

struct Status {
    DaemonState state = DaemonState::kBoot;
    std::uint16_t progress_permille = 0;         // 0..1000, of the current scan/homing
    std::uint32_t fault_bits = 0;                // fault::* bits, reserved bits zero
    std::uint64_t timestamp_us = 0;              // device CLOCK_MONOTONIC when the report was built, µs
    std::uint32_t session_id = 0;                // active session, 0 = none
    std::uint32_t frame_count = 0;               // camera frames processed since boot
    std::uint32_t dropped_frame_count = 0;       // camera frames lost (sequence gaps) since boot
    std::uint32_t undelivered_report_count = 0;  // reports the host did not poll in time, since boot

    friend bool operator==(const Status&, const Status&) = default;
};

// Errors (field names "Status.*", offsets into the report):
//   kWrongLength (not 64/1024), kUnknownReport (byte 0 != 0x02),
//   kFieldOutOfRange (state > 6, progress > 1000),
//   kBadMagic (reserved fault bits or padding not zero).
Result<Status> decode_status(ByteSpan report);

// Writes exactly report.size() (64 or 1024) bytes. Errors: kWrongLength for
// any other buffer size; the decoder's range and reserved-bit cases.
Result<std::size_t> encode(const Status& status, MutableByteSpan report);

}  // namespace emask::protocol::hid
