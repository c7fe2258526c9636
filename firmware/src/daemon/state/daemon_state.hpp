// The daemon's state machine (docs/firmware-state.md): which state emaskd is
// in, which faults are latched and which of their causes are still present,
// and which host commands each state admits.
//
// Pure bookkeeping: no I/O, no threads, no clock of its own (every call is
// given `now`). The control loop owns the one instance and is its only
// caller, so it has no lock; it reports every state change to a listener,
// which the daemon uses to log it.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

#include "emask/drivers/clock.hpp"
#include "emask/protocol/hid/opcode.hpp"
#include "emask/protocol/hid/reply.hpp"
#include "emask/protocol/hid/status.hpp"

namespace emask::firmware::daemon {

struct Transition {
    protocol::hid::DaemonState from;
    protocol::hid::DaemonState to;
    std::string reason;          // why, for the log ("start-scan", "estop (e-stop pressed)")
    drivers::MonotonicUs at_us;  // when (the `now` of the call that changed the state)
};

// Warnings are latched and reported but do not stop operation: a host that
// polls too slowly or a frame with too many spots is no reason to stop a scan.
inline constexpr std::uint32_t kWarningFaultBits =
    protocol::hid::fault::kHidOverflow | protocol::hid::fault::kTrackerOverflow;
// Every other defined bit stops operation (state Fault, or Estop for kEstop).
inline constexpr std::uint32_t kFatalFaultBits = protocol::hid::fault::kAll & ~kWarningFaultBits;
// Number of defined fault bits (bit indexes 0 .. kFaultBitCount - 1).
inline constexpr unsigned kFaultBitCount = 12;
static_assert(protocol::hid::fault::kAll == (1U << kFaultBitCount) - 1);

// True if `bits` holds any fatal bit (reserved bits are ignored).
constexpr bool is_fatal_fault(std::uint32_t bits) noexcept { return (bits & kFatalFaultBits) != 0; }

// The admission table (docs/firmware-state.md "Command admission"): kOk, or
// the Reply code for `opcode` in `state` (kBusy in Boot, kBadState during an
// activity, kFaultActive in Fault/Estop). kUnknownOpcode for a value outside
// the Opcode enum or a state outside DaemonState.
protocol::hid::ResultCode admit_command(protocol::hid::DaemonState state,
                                        protocol::hid::Opcode opcode) noexcept;

class DaemonStateMachine {
public:
    // Called on every state change, after it (the daemon logs it).
    using Listener = std::function<void(const Transition&)>;

    // Starts in Boot with nothing latched.
    explicit DaemonStateMachine(Listener on_transition = {});

    protocol::hid::DaemonState state() const noexcept { return state_; }
    std::uint32_t latched_faults() const noexcept { return latched_; }  // Status.fault_bits
    std::uint32_t active_causes() const noexcept { return active_; }    // conditions still present
    // The reason the bit was last raised; "" if never raised or bit >= kFaultBitCount.
    const std::string& fault_reason(unsigned bit) const;
    // The latched faults for logs: "estop (e-stop pressed), light_timeout (no answer)"; "none" when
    // nothing is latched.
    std::string describe_faults() const;

    // kOk, or the Reply code for `opcode` in the current state (admit_command).
    protocol::hid::ResultCode admit(protocol::hid::Opcode opcode) const noexcept;

    // Boot -> Idle; -> Estop if the e-stop is still pressed, -> Fault if a fatal fault was latched
    // during boot. False (no change) when not in Boot.
    bool finish_boot(drivers::MonotonicUs now);

    // Idle -> Homing|Scanning|Tracking, and Homing -> Scanning (a start-scan that homed first).
    // False and no change otherwise (another state, or `activity` not one of those three).
    bool begin(protocol::hid::DaemonState activity, std::string_view reason, drivers::MonotonicUs now);

    // Homing|Scanning|Tracking -> Idle; false (no change) otherwise.
    bool end_activity(std::string_view reason, drivers::MonotonicUs now);

    // Latches `bits` (reserved bits ignored) and marks their causes active. kEstop -> Estop from
    // any state (Estop overrides everything; other faults raised in Estop latch but the state
    // stays Estop). Any other fatal bit -> Fault from any state but Estop. Warning bits only
    // latch. Raising an already active bit again changes nothing (no duplicate transition, the
    // first reason is kept). In Boot the bits latch but the state stays Boot: finish_boot()
    // decides, so that a fault can never skip the boot checks.
    void raise(std::uint32_t bits, std::string_view reason, drivers::MonotonicUs now);

    // The conditions went away; the bits stay latched. When kEstop's cause goes: Estop -> Fault
    // (left by clear-fault).
    void cause_gone(std::uint32_t bits, drivers::MonotonicUs now);

    struct ClearResult {
        protocol::hid::ResultCode code;  // kOk, or kFaultActive if a requested bit's cause is still present
        std::uint32_t cleared;           // bits that were latched and are now clear
        std::uint32_t still_active;      // requested latched bits kept because their cause is present
    };
    // mask 0 = every latched bit. Clears the requested latched bits whose cause is gone. code kOk
    // when every requested latched bit was cleared, kFaultActive when some requested bit's cause
    // is still active (those stay, the others are cleared). When no fatal bit remains latched and
    // the state is Fault -> Idle. Bits requested but not latched are ignored.
    ClearResult clear(std::uint32_t mask, drivers::MonotonicUs now);

private:
    void change_state(protocol::hid::DaemonState to, std::string reason, drivers::MonotonicUs now);

    Listener on_transition_;
    protocol::hid::DaemonState state_ = protocol::hid::DaemonState::kBoot;
    std::uint32_t latched_ = 0;
    std::uint32_t active_ = 0;
    std::array<std::string, kFaultBitCount> reasons_{};
};

}  // namespace emask::firmware::daemon
