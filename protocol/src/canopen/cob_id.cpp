#include "emask/protocol/canopen/cob_id.hpp"

namespace emask::protocol::canopen {

const char* to_string(CobFunction f) noexcept {
    switch (f) {
        case CobFunction::kNmt: return "nmt";
        case CobFunction::kSync: return "sync";
        case CobFunction::kEmcy: return "emcy";
        case CobFunction::kTpdo1: return "tpdo1";
        case CobFunction::kRpdo1: return "rpdo1";
        case CobFunction::kTpdo2: return "tpdo2";
        case CobFunction::kRpdo2: return "rpdo2";
        case CobFunction::kTpdo3: return "tpdo3";
        case CobFunction::kRpdo3: return "rpdo3";
        case CobFunction::kTpdo4: return "tpdo4";
        case CobFunction::kRpdo4: return "rpdo4";
        case CobFunction::kSdoResponse: return "sdo-response";
        case CobFunction::kSdoRequest: return "sdo-request";
        case CobFunction::kHeartbeat: return "heartbeat";
    }
    return "unknown";
}

Result<std::uint16_t> make_cob_id(CobFunction function, std::uint8_t node) noexcept {
    const bool ok = is_broadcast(function) ? node == 0 : is_valid_node_id(node);
    if (!ok) return fail(ErrorCode::kFieldOutOfRange, "CobId.node", 0);
    return static_cast<std::uint16_t>(base_id(function) + node);
}

Result<CobId> decode_cob_id(std::uint32_t id) noexcept {
    if (id > 0x7FF) return fail(ErrorCode::kFieldOutOfRange, "CobId", 0);
    if (id == 0x000) return CobId{CobFunction::kNmt, 0};
    if (id == 0x080) return CobId{CobFunction::kSync, 0};
    const auto node = static_cast<std::uint8_t>(id & 0x7F);
    if (node == 0) return fail(ErrorCode::kFieldOutOfRange, "CobId", 0);
    // Every per-node function occupies one 128-id block starting at its base.
    constexpr CobFunction kByBlock[16] = {
        CobFunction::kNmt,                              // 0x000..0x07F: only 0x000 is used
        CobFunction::kEmcy,        CobFunction::kEmcy,  // 0x080 block (0x100 block is unused)
        CobFunction::kTpdo1,       CobFunction::kRpdo1,      CobFunction::kTpdo2, CobFunction::kRpdo2,
        CobFunction::kTpdo3,       CobFunction::kRpdo3,      CobFunction::kTpdo4, CobFunction::kRpdo4,
        CobFunction::kSdoResponse, CobFunction::kSdoRequest, CobFunction::kNmt,  // 0x680..0x6FF: unused
        CobFunction::kHeartbeat,   CobFunction::kNmt,  // 0x780..0x7FF: unused (LSS, ...)
    };
    const unsigned block = id >> 7;
    if (block == 0 || block == 2 || block == 13 || block == 15) {
        return fail(ErrorCode::kFieldOutOfRange, "CobId", 0);
    }
    return CobId{kByBlock[block], node};
}

}  // namespace emask::protocol::canopen
