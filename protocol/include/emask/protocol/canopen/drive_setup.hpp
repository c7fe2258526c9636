// The ordered SDO writes a master performs to put the turntable drive into the
// emask configuration: the default PDO mapping (pdo.hpp) and heartbeat. It is
// data: the master's I/O loop walks the list with an SdoClient, one download
// per entry, stopping at the first abort unless the entry is `optional`.
//
// Preconditions (the master's job, not SDO writes): the master already
// produces its own heartbeat, and the drive is in NMT pre-operational (send
// NMT 0x80 first; after the list, NMT 0x01 starts the PDOs).
//
// Per PDO, following the CiA 301 remap sequence (CANopenNode refuses any
// other order):
//   1. comm sub1 = COB-ID | bit 31           (invalidate; TPDOs also bit 30, no RTR)
//   2. comm sub2 = transmission type         (allowed while invalid)
//   3. mapping sub0 = 0                      (unlock the mapping)
//   4. mapping sub1..n = entries
//   5. mapping sub0 = n
//   6. comm sub1 = COB-ID                    (re-enable, bit 31 clear)
// then TPDO3/4 and RPDO3/4 are invalidated (optional: a drive may lack them),
// then 0x1017 = drive heartbeat period and 0x1016:1 = master node + timeout.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "emask/protocol/error.hpp"

namespace emask::protocol::canopen {

struct SdoWrite {
    std::uint16_t index = 0;
    std::uint8_t sub = 0;
    std::uint8_t size = 4;    // bytes on the wire: 1, 2 or 4 (the object's type)
    std::uint32_t value = 0;  // little-endian on the wire, low `size` bytes
    bool optional = false;    // abort 0x06020000 / 0x06090011 (object missing) is not fatal

    // The `size` value bytes to pass to SdoClient::start_download().
    constexpr std::array<std::uint8_t, 4> bytes() const noexcept {
        return {static_cast<std::uint8_t>(value), static_cast<std::uint8_t>(value >> 8),
                static_cast<std::uint8_t>(value >> 16), static_cast<std::uint8_t>(value >> 24)};
    }

    friend bool operator==(const SdoWrite&, const SdoWrite&) = default;
};

struct DriveSetupParams {
    std::uint8_t drive_node = 0;              // 1..127
    std::uint8_t master_node = 0;             // 1..127, != drive_node: the master's heartbeat id
    std::uint16_t drive_heartbeat_ms = 100;   // 0x1017 on the drive (0 = off)
    std::uint16_t master_heartbeat_ms = 100;  // the master's own producer period
    std::uint16_t master_timeout_ms = 300;    // 0x1016:1 on the drive (0 = not monitored)
};

// 4 PDOs x 7 writes (5 + 2 entries) + 4 disables + 2 heartbeat objects.
inline constexpr std::size_t kDriveSetupWriteCount = 4 * 7 + 4 + 2;

using DriveSetupWrites = std::array<SdoWrite, kDriveSetupWriteCount>;

// Errors: kFieldOutOfRange "DriveSetupParams.drive_node" / ".master_node"
// (not 1..127); kInconsistent "DriveSetupParams.master_node" (== drive node);
// kInconsistent "DriveSetupParams.master_timeout_ms" (non-zero but not greater
// than master_heartbeat_ms, or master_heartbeat_ms is 0: the consumer time
// must exceed the producer time).
Result<DriveSetupWrites> drive_setup_writes(const DriveSetupParams& params) noexcept;

}  // namespace emask::protocol::canopen
