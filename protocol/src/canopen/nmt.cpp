#include "emask/protocol/canopen/nmt.hpp"

#include "emask/protocol/canopen/cob_id.hpp"

namespace emask::protocol::canopen {
namespace {

bool is_nmt_command(std::uint8_t cs) noexcept {
    switch (static_cast<NmtCommand>(cs)) {
        case NmtCommand::kStart:
        case NmtCommand::kStop:
        case NmtCommand::kEnterPreOperational:
        case NmtCommand::kResetNode:
        case NmtCommand::kResetCommunication: return true;
    }
    return false;
}

bool is_nmt_state(std::uint8_t s) noexcept {
    switch (static_cast<NmtState>(s)) {
        case NmtState::kBootUp:
        case NmtState::kStopped:
        case NmtState::kOperational:
        case NmtState::kPreOperational: return true;
    }
    return false;
}

}  // namespace

const char* to_string(NmtCommand command) noexcept {
    switch (command) {
        case NmtCommand::kStart: return "start";
        case NmtCommand::kStop: return "stop";
        case NmtCommand::kEnterPreOperational: return "enter-pre-operational";
        case NmtCommand::kResetNode: return "reset-node";
        case NmtCommand::kResetCommunication: return "reset-communication";
    }
    return "unknown";
}

const char* to_string(NmtState state) noexcept {
    switch (state) {
        case NmtState::kBootUp: return "boot-up";
        case NmtState::kStopped: return "stopped";
        case NmtState::kOperational: return "operational";
        case NmtState::kPreOperational: return "pre-operational";
    }
    return "unknown";
}

Result<CanFrame> encode_nmt(const NmtMessage& message) noexcept {
    const auto cs = static_cast<std::uint8_t>(message.command);
    if (!is_nmt_command(cs)) return fail(ErrorCode::kUnknownOpcode, "Nmt.command", kCanDataOffset);
    if (message.node > kMaxNodeId) return fail(ErrorCode::kFieldOutOfRange, "Nmt.node", kCanDataOffset + 1);
    const std::uint8_t payload[2] = {cs, message.node};
    return make_frame(0x000, payload);
}

Result<NmtMessage> decode_nmt(const CanFrame& frame) noexcept {
    auto id = check_frame(frame);
    if (!id) return id.error();
    if (*id != 0x000) return fail(ErrorCode::kFieldOutOfRange, "Nmt.cob_id", kCanIdOffset);
    if (frame.len != 2) return fail(ErrorCode::kWrongLength, "Nmt.len", kCanLenOffset);
    if (!is_nmt_command(frame.data[0])) return fail(ErrorCode::kUnknownOpcode, "Nmt.command", kCanDataOffset);
    if (frame.data[1] > kMaxNodeId) return fail(ErrorCode::kFieldOutOfRange, "Nmt.node", kCanDataOffset + 1);
    return NmtMessage{static_cast<NmtCommand>(frame.data[0]), frame.data[1]};
}

Result<CanFrame> encode_heartbeat(const Heartbeat& heartbeat) noexcept {
    if (!is_valid_node_id(heartbeat.node))
        return fail(ErrorCode::kFieldOutOfRange, "Heartbeat.node", kCanIdOffset);
    const auto state = static_cast<std::uint8_t>(heartbeat.state);
    if (!is_nmt_state(state)) return fail(ErrorCode::kFieldOutOfRange, "Heartbeat.state", kCanDataOffset);
    const std::uint8_t payload[1] = {state};
    return make_frame(base_id(CobFunction::kHeartbeat) + heartbeat.node, payload);
}

Result<Heartbeat> decode_heartbeat(const CanFrame& frame) noexcept {
    auto id = check_frame(frame);
    if (!id) return id.error();
    auto cob = decode_cob_id(*id);
    if (!cob || cob->function != CobFunction::kHeartbeat) {
        return fail(ErrorCode::kFieldOutOfRange, "Heartbeat.cob_id", kCanIdOffset);
    }
    if (frame.len != 1) return fail(ErrorCode::kWrongLength, "Heartbeat.len", kCanLenOffset);
    if (!is_nmt_state(frame.data[0]))
        return fail(ErrorCode::kFieldOutOfRange, "Heartbeat.state", kCanDataOffset);
    return Heartbeat{cob->node, static_cast<NmtState>(frame.data[0])};
}

Result<std::uint32_t> encode_heartbeat_consumer(const HeartbeatConsumer& entry) noexcept {
    if (entry.node > kMaxNodeId) return fail(ErrorCode::kFieldOutOfRange, "HeartbeatConsumer.node", 2);
    return (static_cast<std::uint32_t>(entry.node) << 16) | entry.time_ms;
}

Result<HeartbeatConsumer> decode_heartbeat_consumer(std::uint32_t value) noexcept {
    if (value >> 24) return fail(ErrorCode::kFieldOutOfRange, "HeartbeatConsumer.reserved", 3);
    const auto node = static_cast<std::uint8_t>(value >> 16);
    if (node > kMaxNodeId) return fail(ErrorCode::kFieldOutOfRange, "HeartbeatConsumer.node", 2);
    return HeartbeatConsumer{node, static_cast<std::uint16_t>(value)};
}

}  // namespace emask::protocol::canopen
