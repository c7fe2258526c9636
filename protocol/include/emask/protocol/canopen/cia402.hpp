// CiA 402 drive profile: statusword / controlword, the power state machine,
// modes of operation, homing status and the profile-position set-point
// handshake. Pure functions over 16-bit words; object indices are in
// objects.hpp.
#pragma once

#include <cstdint>

#include "emask/protocol/error.hpp"

namespace emask::protocol::canopen::cia402 {

// ------------------------------------------------------------ statusword ---

namespace sw {
inline constexpr std::uint16_t kReadyToSwitchOn = 1U << 0;
inline constexpr std::uint16_t kSwitchedOn = 1U << 1;
inline constexpr std::uint16_t kOperationEnabled = 1U << 2;
inline constexpr std::uint16_t kFault = 1U << 3;
inline constexpr std::uint16_t kVoltageEnabled = 1U << 4;  // not part of the state
inline constexpr std::uint16_t kQuickStop = 1U << 5;       // 0 = quick stop active
inline constexpr std::uint16_t kSwitchOnDisabled = 1U << 6;
inline constexpr std::uint16_t kWarning = 1U << 7;
inline constexpr std::uint16_t kRemote = 1U << 9;
inline constexpr std::uint16_t kTargetReached = 1U << 10;  // meaning depends on mode and halt
inline constexpr std::uint16_t kInternalLimit = 1U << 11;
inline constexpr std::uint16_t kModeBit12 = 1U << 12;
inline constexpr std::uint16_t kModeBit13 = 1U << 13;
// Mode-specific names of bits 12 and 13.
inline constexpr std::uint16_t kSetPointAcknowledge = kModeBit12;  // PP
inline constexpr std::uint16_t kFollowingError = kModeBit13;       // PP
inline constexpr std::uint16_t kSpeedZero = kModeBit12;            // PV: speed is 0
inline constexpr std::uint16_t kMaxSlippage = kModeBit13;          // PV
inline constexpr std::uint16_t kHomingAttained = kModeBit12;       // HM
inline constexpr std::uint16_t kHomingError = kModeBit13;          // HM
}  // namespace sw

enum class PowerState : std::uint8_t {
    kNotReadyToSwitchOn,   // sw & 0x4F == 0x00
    kSwitchOnDisabled,     // sw & 0x4F == 0x40
    kReadyToSwitchOn,      // sw & 0x6F == 0x21
    kSwitchedOn,           // sw & 0x6F == 0x23
    kOperationEnabled,     // sw & 0x6F == 0x27
    kQuickStopActive,      // sw & 0x6F == 0x07
    kFaultReactionActive,  // sw & 0x4F == 0x0F
    kFault,                // sw & 0x4F == 0x08
};

inline constexpr int kPowerStateCount = 8;

const char* to_string(PowerState state) noexcept;

// Mask and value that identify `state` in a statusword.
struct StateMask {
    std::uint16_t mask;
    std::uint16_t value;
};
StateMask state_mask(PowerState state) noexcept;

// The power state in a statusword (bits 0..3, 5, 6; others ignored).
// Errors: kFieldOutOfRange "Statusword.state" for a bit pattern that is no
// state (e.g. 0x0001).
Result<PowerState> decode_power_state(std::uint16_t statusword) noexcept;

// ----------------------------------------------------------- controlword ---

namespace cw {
inline constexpr std::uint16_t kSwitchOn = 1U << 0;
inline constexpr std::uint16_t kEnableVoltage = 1U << 1;
inline constexpr std::uint16_t kQuickStop = 1U << 2;  // active low: 0 = quick stop
inline constexpr std::uint16_t kEnableOperation = 1U << 3;
inline constexpr std::uint16_t kModeBit4 = 1U << 4;
inline constexpr std::uint16_t kModeBit5 = 1U << 5;
inline constexpr std::uint16_t kModeBit6 = 1U << 6;
inline constexpr std::uint16_t kFaultReset = 1U << 7;  // acts on a 0 -> 1 edge
inline constexpr std::uint16_t kHalt = 1U << 8;
inline constexpr std::uint16_t kModeBit9 = 1U << 9;
// Mode-specific names.
inline constexpr std::uint16_t kNewSetPoint = kModeBit4;           // PP: rising edge takes 0x607A
inline constexpr std::uint16_t kChangeSetImmediately = kModeBit5;  // PP
inline constexpr std::uint16_t kRelative = kModeBit6;              // PP: target is relative
inline constexpr std::uint16_t kHomingStart = kModeBit4;           // HM: rising edge starts homing
// Bits driven by the power state machine; the rest belong to the mode.
inline constexpr std::uint16_t kStateMachineBits = 0x008F;
inline constexpr std::uint16_t kModeBits = kModeBit4 | kModeBit5 | kModeBit6 | kHalt | kModeBit9;
}  // namespace cw

enum class DriveCommand : std::uint8_t {
    kShutdown,          // 0x06: -> ready to switch on
    kSwitchOn,          // 0x07: -> switched on
    kEnableOperation,   // 0x0F: -> operation enabled
    kDisableVoltage,    // 0x00: -> switch on disabled
    kQuickStop,         // 0x02: -> quick stop active (from operation enabled)
    kDisableOperation,  // 0x07: operation enabled -> switched on
    kFaultReset,        // 0x80: fault -> switch on disabled on the 0 -> 1 edge of bit 7
};

const char* to_string(DriveCommand command) noexcept;

// The state-machine bits (mask cw::kStateMachineBits) of a command.
constexpr std::uint16_t command_bits(DriveCommand command) noexcept {
    switch (command) {
        case DriveCommand::kShutdown: return 0x0006;
        case DriveCommand::kSwitchOn: return 0x0007;
        case DriveCommand::kEnableOperation: return 0x000F;
        case DriveCommand::kDisableVoltage: return 0x0000;
        case DriveCommand::kQuickStop: return 0x0002;
        case DriveCommand::kDisableOperation: return 0x0007;
        case DriveCommand::kFaultReset: return 0x0080;
    }
    return 0;
}

// A full controlword: the command's state-machine bits plus the caller's
// mode bits (4..6, 8 halt, 9) from `mode_bits`; other bits of mode_bits are
// dropped. Keeping the mode bits separate stops a per-cycle rebuild from
// wiping the PP set-point bit.
constexpr std::uint16_t make_controlword(DriveCommand command, std::uint16_t mode_bits = 0) noexcept {
    return static_cast<std::uint16_t>(command_bits(command) | (mode_bits & cw::kModeBits));
}

// What a drive reads in bits 0..3 (bit 7 is the separate fault-reset edge):
// bit 1 clear = disable voltage; else bit 2 clear = quick stop; else bit 0
// clear = shutdown; else bit 3 clear = switch on (= disable operation when
// enabled); else enable operation. Total: every word maps to one command.
DriveCommand decode_command(std::uint16_t controlword) noexcept;

// True when bit 7 rises from `previous` to `current`: the only fault reset.
constexpr bool is_fault_reset_edge(std::uint16_t previous, std::uint16_t current) noexcept {
    return (previous & cw::kFaultReset) == 0 && (current & cw::kFaultReset) != 0;
}

// The state-machine bits of the next controlword that moves a drive in
// `state` one transition toward operation enabled, given the controlword
// sent last cycle:
//   not ready to switch on        0x00  (the drive leaves it by itself)
//   switch on disabled            0x06  shutdown
//   ready to switch on            0x07  switch on
//   switched on                   0x0F  enable operation
//   operation enabled             0x0F  (stay)
//   quick stop active             0x00  disable voltage, then the normal path
//                                       (resuming with 0x0F depends on 0x605A)
//   fault reaction active         0x00  wait; bit 7 low prepares the edge
//   fault                         0x80 if bit 7 was low last cycle, else 0x00:
//                                 bit 7 is low for at least one cycle, then
//                                 rises; a drive that stays in fault gets a
//                                 new edge every other cycle.
// OR the mode bits into the result with make_controlword()-style masking.
std::uint16_t next_controlword_toward_enabled(PowerState state, std::uint16_t previous_controlword) noexcept;

// ------------------------------------------------------ modes of operation ---

enum class OperationMode : std::int8_t {
    kProfilePosition = 1,
    kProfileVelocity = 3,
    kHoming = 6,
};

const char* to_string(OperationMode mode) noexcept;

// 0x6060 / 0x6061 value to mode.
// Errors: kFieldOutOfRange "ModesOfOperation" for any mode emask does not
// drive (0 none, 2 vl, 4 pt, 7 ip, 8..10 cyclic, negative vendor modes ...).
Result<OperationMode> decode_operation_mode(std::int8_t value) noexcept;

// 0x6502 supported drive modes: bit 0 PP, bit 2 PV, bit 5 HM (bit = mode - 1).
constexpr std::uint32_t supported_mode_bit(OperationMode mode) noexcept {
    return 1U << (static_cast<unsigned>(static_cast<std::int8_t>(mode)) - 1U);
}
constexpr bool supports_mode(std::uint32_t supported_drive_modes, OperationMode mode) noexcept {
    return (supported_drive_modes & supported_mode_bit(mode)) != 0;
}

// ----------------------------------------------------------------- homing ---

inline constexpr std::uint16_t kHomingStatusMask = 0x3400;  // bits 13, 12, 10

enum class HomingStatus : std::uint8_t {
    kInProgress,    // 0x0000
    kInterrupted,   // 0x0400: interrupted or not started
    kAttained,      // 0x1000: homed, target not reached yet
    kCompleted,     // 0x1400: homed and target reached
    kErrorMoving,   // 0x2000: error, velocity not zero
    kErrorStopped,  // 0x2400: error, velocity zero
};

const char* to_string(HomingStatus status) noexcept;

// Homing status from a statusword in homing mode (only bits 13, 12, 10 count).
// Errors: kFieldOutOfRange "Statusword.homing" for 0x3000 and 0x3400, which
// the profile does not define.
Result<HomingStatus> decode_homing_status(std::uint16_t statusword) noexcept;

// ------------------------------------------------ profile position handshake ---

// The PP set-point handshake: with 0x607A in the same RPDO, raise bit 4
// (with bit 5 for an immediate change, bit 6 for a relative target), wait for
// statusword bit 12, drop bit 4, wait for bit 12 to clear before the next
// set-point. Some drives show bit 12 right after enable: send the first
// set-point only after pp_ready_for_set_point() is true.
enum class PpPhase : std::uint8_t {
    kIdle,           // no set-point in flight
    kAwaitAck,       // bit 4 high, waiting for statusword bit 12
    kAwaitAckClear,  // bit 4 low again, waiting for bit 12 to drop
};

struct PpSetPointStep {
    PpPhase phase = PpPhase::kIdle;
    std::uint16_t mode_bits = 0;  // bits 4..6 to send this cycle
};

constexpr bool pp_ready_for_set_point(std::uint16_t statusword) noexcept {
    return (statusword & sw::kSetPointAcknowledge) == 0;
}

// One cycle of the handshake. `start` requests a new set-point (honoured in
// kIdle when pp_ready_for_set_point()); `immediate` / `relative` set bits 5 / 6
// while the set-point is in flight.
PpSetPointStep pp_set_point_step(PpPhase phase, std::uint16_t statusword, bool start, bool immediate,
                                 bool relative) noexcept;

}  // namespace emask::protocol::canopen::cia402
