#include "emask/protocol/hid/opcode.hpp"

namespace emask::protocol::hid {

const char* to_string(Opcode opcode) noexcept {
    switch (opcode) {
        case Opcode::kGetInfo: return "get-info";
        case Opcode::kGetStatus: return "get-status";
        case Opcode::kStartScan: return "start-scan";
        case Opcode::kStartTracking: return "start-tracking";
        case Opcode::kSetSpots: return "set-spots";
        case Opcode::kStop: return "stop";
        case Opcode::kSetLight: return "set-light";
        case Opcode::kListSessions: return "list-sessions";
        case Opcode::kFetchBlob: return "fetch-blob";
        case Opcode::kDeleteSession: return "delete-session";
        case Opcode::kClearFault: return "clear-fault";
    }
    return "unknown";
}

}  // namespace emask::protocol::hid
