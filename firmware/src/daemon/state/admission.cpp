// The command admission table (docs/firmware-state.md "Command admission").
#include "daemon/state/daemon_state.hpp"

namespace emask::firmware::daemon {

namespace {

using protocol::hid::DaemonState;
using protocol::hid::Opcode;
using protocol::hid::ResultCode;

// Reading sessions never touches the hardware, so it is allowed whenever the
// daemon is up; deleting one is refused during an activity only because the
// storage thread may be writing that session.
ResultCode admit_in_activity(DaemonState state, Opcode opcode) noexcept {
    const bool tracking = state == DaemonState::kTracking;
    switch (opcode) {
        case Opcode::kStop:
        case Opcode::kListSessions:
        case Opcode::kFetchBlob:
        case Opcode::kClearFault:  // only warning bits can be latched here: harmless
            return ResultCode::kOk;
        case Opcode::kSetSpots:  // live re-seed
        case Opcode::kSetLight:  // live coax adjust, still limited
            return tracking ? ResultCode::kOk : ResultCode::kBadState;
        case Opcode::kStartScan:
        case Opcode::kStartTracking:
        case Opcode::kDeleteSession: return ResultCode::kBadState;
        case Opcode::kGetInfo:
        case Opcode::kGetStatus: return ResultCode::kOk;
    }
    return ResultCode::kUnknownOpcode;
}

// Faulted: nothing may move or light up, but the host may still look, stop,
// clean up and clear.
ResultCode admit_when_faulted(Opcode opcode) noexcept {
    switch (opcode) {
        case Opcode::kStartScan:
        case Opcode::kStartTracking:
        case Opcode::kSetSpots:
        case Opcode::kSetLight: return ResultCode::kFaultActive;
        case Opcode::kGetInfo:
        case Opcode::kGetStatus:
        case Opcode::kStop:
        case Opcode::kListSessions:
        case Opcode::kFetchBlob:
        case Opcode::kDeleteSession:
        case Opcode::kClearFault: return ResultCode::kOk;
    }
    return ResultCode::kUnknownOpcode;
}

}  // namespace

ResultCode admit_command(DaemonState state, Opcode opcode) noexcept {
    if (!protocol::hid::is_known_opcode(static_cast<std::uint8_t>(opcode))) return ResultCode::kUnknownOpcode;
    if (opcode == Opcode::kGetInfo || opcode == Opcode::kGetStatus) return ResultCode::kOk;
    switch (state) {
        case DaemonState::kBoot: return ResultCode::kBusy;
        case DaemonState::kIdle: return ResultCode::kOk;
        case DaemonState::kHoming:
        case DaemonState::kScanning:
        case DaemonState::kTracking: return admit_in_activity(state, opcode);
        case DaemonState::kFault:
        case DaemonState::kEstop: return admit_when_faulted(opcode);
    }
    return ResultCode::kUnknownOpcode;
}

}  // namespace emask::firmware::daemon
