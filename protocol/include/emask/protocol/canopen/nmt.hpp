// NMT module control (COB-ID 0x000) and heartbeat / boot-up (0x700 + node),
// plus the heartbeat producer (0x1017) and consumer (0x1016) object values.
//
//   NMT:       DLC 2, [command, node]; node 0 addresses all nodes.
//   Heartbeat: DLC 1, [state]; boot-up is the state 0x00.
#pragma once

#include <cstdint>

#include "emask/protocol/canopen/frame.hpp"
#include "emask/protocol/error.hpp"

namespace emask::protocol::canopen {

enum class NmtCommand : std::uint8_t {
    kStart = 0x01,                // -> operational
    kStop = 0x02,                 // -> stopped
    kEnterPreOperational = 0x80,  // -> pre-operational
    kResetNode = 0x81,            // application reset, then boot-up
    kResetCommunication = 0x82,   // communication reset, then boot-up
};

inline constexpr std::uint8_t kNmtAllNodes = 0;

const char* to_string(NmtCommand command) noexcept;

struct NmtMessage {
    NmtCommand command = NmtCommand::kStart;
    std::uint8_t node = kNmtAllNodes;  // 0 = all nodes, else 1..127

    friend bool operator==(const NmtMessage&, const NmtMessage&) = default;
};

// Errors: kUnknownOpcode "Nmt.command" (not one of the five commands);
//         kFieldOutOfRange "Nmt.node" (node > 127).
Result<CanFrame> encode_nmt(const NmtMessage& message) noexcept;

// Errors: check_frame() errors; kFieldOutOfRange "Nmt.cob_id" (id != 0);
//         kWrongLength "Nmt.len" (len != 2); kUnknownOpcode "Nmt.command";
//         kFieldOutOfRange "Nmt.node" (node > 127).
Result<NmtMessage> decode_nmt(const CanFrame& frame) noexcept;

// NMT state as reported by heartbeat. Bit 7 (the node-guarding toggle) is
// never set in heartbeat messages, so a value with it set is rejected.
enum class NmtState : std::uint8_t {
    kBootUp = 0x00,
    kStopped = 0x04,
    kOperational = 0x05,  // the only state in which PDOs run
    kPreOperational = 0x7F,
};

const char* to_string(NmtState state) noexcept;

struct Heartbeat {
    std::uint8_t node = 1;  // 1..127
    NmtState state = NmtState::kBootUp;

    friend bool operator==(const Heartbeat&, const Heartbeat&) = default;
};

// Errors: kFieldOutOfRange "Heartbeat.node" (not 1..127);
//         kFieldOutOfRange "Heartbeat.state" (not a defined state).
Result<CanFrame> encode_heartbeat(const Heartbeat& heartbeat) noexcept;

// Errors: check_frame() errors; kFieldOutOfRange "Heartbeat.cob_id" (id not
// 0x701..0x77F); kWrongLength "Heartbeat.len" (len != 1);
// kFieldOutOfRange "Heartbeat.state" (undefined state, toggle bit set).
Result<Heartbeat> decode_heartbeat(const CanFrame& frame) noexcept;

// 0x1016:n heartbeat consumer entry: node id in bits 16..23, time in bits
// 0..15 (ms), bits 24..31 zero. Node 0 or time 0 means the entry is unused.
// The consumer time must exceed the producer's 0x1017 period.
struct HeartbeatConsumer {
    std::uint8_t node = 0;      // producer to monitor, 0..127 (0 = unused)
    std::uint16_t time_ms = 0;  // 0 = unused

    friend bool operator==(const HeartbeatConsumer&, const HeartbeatConsumer&) = default;
};

// Errors: kFieldOutOfRange "HeartbeatConsumer.node" (node > 127).
Result<std::uint32_t> encode_heartbeat_consumer(const HeartbeatConsumer& entry) noexcept;

// Errors: kFieldOutOfRange "HeartbeatConsumer.reserved" (bits 24..31 set);
//         kFieldOutOfRange "HeartbeatConsumer.node" (node > 127).
Result<HeartbeatConsumer> decode_heartbeat_consumer(std::uint32_t value) noexcept;

}  // namespace emask::protocol::canopen
