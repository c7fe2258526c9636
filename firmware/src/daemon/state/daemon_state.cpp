// DaemonStateMachine: states, latched faults and their causes
// (docs/firmware-state.md "States and faults").
#include "daemon/state/daemon_state.hpp"

#include <utility>

namespace emask::firmware::daemon {

namespace {

using protocol::hid::DaemonState;
namespace fault = protocol::hid::fault;

constexpr std::uint32_t bit_of(unsigned index) noexcept { return 1U << index; }

bool is_activity(DaemonState state) noexcept {
    return state == DaemonState::kHoming || state == DaemonState::kScanning ||
           state == DaemonState::kTracking;
}

// "drive_fault, light_timeout": the names of the defined bits in `bits`.
std::string bit_names(std::uint32_t bits) {
    std::string out;
    for (unsigned i = 0; i < kFaultBitCount; ++i) {
        if ((bits & bit_of(i)) == 0) continue;
        if (!out.empty()) out += ", ";
        out += protocol::hid::fault_bit_name(i);
    }
    return out;
}

}  // namespace

DaemonStateMachine::DaemonStateMachine(Listener on_transition) : on_transition_(std::move(on_transition)) {}

const std::string& DaemonStateMachine::fault_reason(unsigned bit) const {
    static const std::string kNever;
    return bit < kFaultBitCount ? reasons_[bit] : kNever;
}

std::string DaemonStateMachine::describe_faults() const {
    if (latched_ == 0) return "none";
    std::string out;
    for (unsigned i = 0; i < kFaultBitCount; ++i) {
        if ((latched_ & bit_of(i)) == 0) continue;
        if (!out.empty()) out += ", ";
        out += protocol::hid::fault_bit_name(i);
        if (!reasons_[i].empty()) out += " (" + reasons_[i] + ")";
    }
    return out;
}

protocol::hid::ResultCode DaemonStateMachine::admit(protocol::hid::Opcode opcode) const noexcept {
    return admit_command(state_, opcode);
}

bool DaemonStateMachine::finish_boot(drivers::MonotonicUs now) {
    if (state_ != DaemonState::kBoot) return false;
    if ((active_ & fault::kEstop) != 0) {
        change_state(DaemonState::kEstop, "boot: " + describe_faults(), now);
    } else if (is_fatal_fault(latched_)) {
        change_state(DaemonState::kFault, "boot: " + describe_faults(), now);
    } else {
        change_state(DaemonState::kIdle, "boot complete", now);
    }
    return true;
}

bool DaemonStateMachine::begin(DaemonState activity, std::string_view reason, drivers::MonotonicUs now) {
    const bool allowed = (state_ == DaemonState::kIdle && is_activity(activity)) ||
                         (state_ == DaemonState::kHoming && activity == DaemonState::kScanning);
    if (!allowed) return false;
    change_state(activity, std::string(reason), now);
    return true;
}

bool DaemonStateMachine::end_activity(std::string_view reason, drivers::MonotonicUs now) {
    if (!is_activity(state_)) return false;
    change_state(DaemonState::kIdle, std::string(reason), now);
    return true;
}

void DaemonStateMachine::raise(std::uint32_t bits, std::string_view reason, drivers::MonotonicUs now) {
    const std::uint32_t fresh = bits & fault::kAll & ~active_;
    if (fresh == 0) return;
    for (unsigned i = 0; i < kFaultBitCount; ++i) {
        if ((fresh & bit_of(i)) != 0) reasons_[i] = std::string(reason);
    }
    latched_ |= fresh;
    active_ |= fresh;
    // Boot holds until finish_boot(), which sees everything latched here.
    if (state_ == DaemonState::kBoot || state_ == DaemonState::kEstop) return;
    const std::string why = bit_names(fresh) + " (" + std::string(reason) + ")";
    if ((fresh & fault::kEstop) != 0) {
        change_state(DaemonState::kEstop, why, now);
    } else if (is_fatal_fault(fresh) && state_ != DaemonState::kFault) {
        change_state(DaemonState::kFault, why, now);
    }
}

void DaemonStateMachine::cause_gone(std::uint32_t bits, drivers::MonotonicUs now) {
    const std::uint32_t gone = bits & active_;
    active_ &= ~gone;
    // kEstop stays latched, so the daemon waits in Fault for an explicit
    // clear-fault: releasing the button alone never restarts anything.
    if ((gone & fault::kEstop) != 0 && state_ == DaemonState::kEstop) {
        change_state(DaemonState::kFault, "estop released", now);
    }
}

DaemonStateMachine::ClearResult DaemonStateMachine::clear(std::uint32_t mask, drivers::MonotonicUs now) {
    const std::uint32_t requested = (mask == 0 ? latched_ : mask) & latched_;
    const std::uint32_t cleared = requested & ~active_;
    const std::uint32_t still_active = requested & active_;
    latched_ &= ~cleared;
    if (state_ == DaemonState::kFault && !is_fatal_fault(latched_)) {
        change_state(DaemonState::kIdle,
                     cleared == 0 ? std::string("clear-fault") : "cleared " + bit_names(cleared), now);
    }
    return {still_active == 0 ? protocol::hid::ResultCode::kOk : protocol::hid::ResultCode::kFaultActive,
            cleared, still_active};
}

void DaemonStateMachine::change_state(DaemonState to, std::string reason, drivers::MonotonicUs now) {
    if (to == state_) return;
    const Transition transition{state_, to, std::move(reason), now};
    state_ = to;
    if (on_transition_) on_transition_(transition);
}

}  // namespace emask::firmware::daemon
