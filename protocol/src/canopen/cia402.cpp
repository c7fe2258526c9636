#include "emask/protocol/canopen/cia402.hpp"

namespace emask::protocol::canopen::cia402 {
namespace {

struct StateEntry {
    PowerState state;
    StateMask mask;
    const char* name;
};

// Statusword table of CiA 402; the masks are disjoint.
constexpr StateEntry kStates[kPowerStateCount] = {
    {PowerState::kNotReadyToSwitchOn, {0x004F, 0x0000}, "not-ready-to-switch-on"},
    {PowerState::kSwitchOnDisabled, {0x004F, 0x0040}, "switch-on-disabled"},
    {PowerState::kReadyToSwitchOn, {0x006F, 0x0021}, "ready-to-switch-on"},
    {PowerState::kSwitchedOn, {0x006F, 0x0023}, "switched-on"},
    {PowerState::kOperationEnabled, {0x006F, 0x0027}, "operation-enabled"},
    {PowerState::kQuickStopActive, {0x006F, 0x0007}, "quick-stop-active"},
    {PowerState::kFaultReactionActive, {0x004F, 0x000F}, "fault-reaction-active"},
    {PowerState::kFault, {0x004F, 0x0008}, "fault"},
};

}  // namespace

const char* to_string(PowerState state) noexcept {
    for (const auto& e : kStates) {
        if (e.state == state) return e.name;
    }
    return "unknown";
}

StateMask state_mask(PowerState state) noexcept {
    for (const auto& e : kStates) {
        if (e.state == state) return e.mask;
    }
    return {0xFFFF, 0xFFFF};
}

Result<PowerState> decode_power_state(std::uint16_t statusword) noexcept {
    for (const auto& e : kStates) {
        if ((statusword & e.mask.mask) == e.mask.value) return e.state;
    }
    return fail(ErrorCode::kFieldOutOfRange, "Statusword.state", 0);
}

const char* to_string(DriveCommand command) noexcept {
    switch (command) {
        case DriveCommand::kShutdown: return "shutdown";
        case DriveCommand::kSwitchOn: return "switch-on";
        case DriveCommand::kEnableOperation: return "enable-operation";
        case DriveCommand::kDisableVoltage: return "disable-voltage";
        case DriveCommand::kQuickStop: return "quick-stop";
        case DriveCommand::kDisableOperation: return "disable-operation";
        case DriveCommand::kFaultReset: return "fault-reset";
    }
    return "unknown";
}

DriveCommand decode_command(std::uint16_t controlword) noexcept {
    if ((controlword & cw::kEnableVoltage) == 0) return DriveCommand::kDisableVoltage;
    if ((controlword & cw::kQuickStop) == 0) return DriveCommand::kQuickStop;
    if ((controlword & cw::kSwitchOn) == 0) return DriveCommand::kShutdown;
    if ((controlword & cw::kEnableOperation) == 0) return DriveCommand::kSwitchOn;
    return DriveCommand::kEnableOperation;
}

std::uint16_t next_controlword_toward_enabled(PowerState state, std::uint16_t previous_controlword) noexcept {
    switch (state) {
        case PowerState::kNotReadyToSwitchOn: return command_bits(DriveCommand::kDisableVoltage);
        case PowerState::kSwitchOnDisabled: return command_bits(DriveCommand::kShutdown);
        case PowerState::kReadyToSwitchOn: return command_bits(DriveCommand::kSwitchOn);
        case PowerState::kSwitchedOn: return command_bits(DriveCommand::kEnableOperation);
        case PowerState::kOperationEnabled: return command_bits(DriveCommand::kEnableOperation);
        case PowerState::kQuickStopActive: return command_bits(DriveCommand::kDisableVoltage);
        case PowerState::kFaultReactionActive: return command_bits(DriveCommand::kDisableVoltage);
        case PowerState::kFault:
            // Bit 7 must be seen low for a cycle before it rises.
            return (previous_controlword & cw::kFaultReset) ? command_bits(DriveCommand::kDisableVoltage)
                                                            : command_bits(DriveCommand::kFaultReset);
    }
    return command_bits(DriveCommand::kDisableVoltage);
}

const char* to_string(OperationMode mode) noexcept {
    switch (mode) {
        case OperationMode::kProfilePosition: return "profile-position";
        case OperationMode::kProfileVelocity: return "profile-velocity";
        case OperationMode::kHoming: return "homing";
    }
    return "unknown";
}

Result<OperationMode> decode_operation_mode(std::int8_t value) noexcept {
    switch (static_cast<OperationMode>(value)) {
        case OperationMode::kProfilePosition:
        case OperationMode::kProfileVelocity:
        case OperationMode::kHoming: return static_cast<OperationMode>(value);
    }
    return fail(ErrorCode::kFieldOutOfRange, "ModesOfOperation", 0);
}

const char* to_string(HomingStatus status) noexcept {
    switch (status) {
        case HomingStatus::kInProgress: return "in-progress";
        case HomingStatus::kInterrupted: return "interrupted";
        case HomingStatus::kAttained: return "attained";
        case HomingStatus::kCompleted: return "completed";
        case HomingStatus::kErrorMoving: return "error-moving";
        case HomingStatus::kErrorStopped: return "error-stopped";
    }
    return "unknown";
}

Result<HomingStatus> decode_homing_status(std::uint16_t statusword) noexcept {
    switch (statusword & kHomingStatusMask) {
        case 0x0000: return HomingStatus::kInProgress;
        case 0x0400: return HomingStatus::kInterrupted;
        case 0x1000: return HomingStatus::kAttained;
        case 0x1400: return HomingStatus::kCompleted;
        case 0x2000: return HomingStatus::kErrorMoving;
        case 0x2400: return HomingStatus::kErrorStopped;
        default: break;
    }
    return fail(ErrorCode::kFieldOutOfRange, "Statusword.homing", 1);
}

PpSetPointStep pp_set_point_step(PpPhase phase, std::uint16_t statusword, bool start, bool immediate,
                                 bool relative) noexcept {
    const auto in_flight_bits = static_cast<std::uint16_t>(
        cw::kNewSetPoint | (immediate ? cw::kChangeSetImmediately : 0) | (relative ? cw::kRelative : 0));
    const bool ack = (statusword & sw::kSetPointAcknowledge) != 0;
    switch (phase) {
        case PpPhase::kIdle:
            if (start && !ack) return {PpPhase::kAwaitAck, in_flight_bits};
            return {PpPhase::kIdle, 0};
        case PpPhase::kAwaitAck:
            if (ack) return {PpPhase::kAwaitAckClear, 0};
            return {PpPhase::kAwaitAck, in_flight_bits};
        case PpPhase::kAwaitAckClear:
            if (!ack) return {PpPhase::kIdle, 0};
            return {PpPhase::kAwaitAckClear, 0};
    }
    return {PpPhase::kIdle, 0};
}

}  // namespace emask::protocol::canopen::cia402
