// CANopen predefined connection set (CiA 301): COB-ID = function code + node id.
//
//   NMT 0x000, SYNC 0x080, EMCY 0x080+n, TPDO1..4 0x180/0x280/0x380/0x480+n,
//   RPDO1..4 0x200/0x300/0x400/0x500+n, SDO server->client 0x580+n,
//   SDO client->server 0x600+n, heartbeat / boot-up 0x700+n;  n = 1..127.
//
// SYNC and EMCY share the 0x080 base: 0x080 itself is SYNC, 0x081..0x0FF EMCY.
#pragma once

#include <cstdint>

#include "emask/protocol/error.hpp"

namespace emask::protocol::canopen {

inline constexpr std::uint8_t kMinNodeId = 1;
inline constexpr std::uint8_t kMaxNodeId = 127;

constexpr bool is_valid_node_id(unsigned node) noexcept { return node >= kMinNodeId && node <= kMaxNodeId; }

enum class CobFunction : std::uint8_t {
    kNmt,          // 0x000, node 0
    kSync,         // 0x080, node 0
    kEmcy,         // 0x080 + node
    kTpdo1,        // 0x180 + node (drive -> master)
    kRpdo1,        // 0x200 + node (master -> drive)
    kTpdo2,        // 0x280 + node
    kRpdo2,        // 0x300 + node
    kTpdo3,        // 0x380 + node
    kRpdo3,        // 0x400 + node
    kTpdo4,        // 0x480 + node
    kRpdo4,        // 0x500 + node
    kSdoResponse,  // 0x580 + node (server -> client, "SDO tx")
    kSdoRequest,   // 0x600 + node (client -> server, "SDO rx")
    kHeartbeat,    // 0x700 + node (heartbeat and boot-up)
};

// Base identifier of a function code (the COB-ID of node 0).
constexpr std::uint16_t base_id(CobFunction f) noexcept {
    switch (f) {
        case CobFunction::kNmt: return 0x000;
        case CobFunction::kSync: return 0x080;
        case CobFunction::kEmcy: return 0x080;
        case CobFunction::kTpdo1: return 0x180;
        case CobFunction::kRpdo1: return 0x200;
        case CobFunction::kTpdo2: return 0x280;
        case CobFunction::kRpdo2: return 0x300;
        case CobFunction::kTpdo3: return 0x380;
        case CobFunction::kRpdo3: return 0x400;
        case CobFunction::kTpdo4: return 0x480;
        case CobFunction::kRpdo4: return 0x500;
        case CobFunction::kSdoResponse: return 0x580;
        case CobFunction::kSdoRequest: return 0x600;
        case CobFunction::kHeartbeat: return 0x700;
    }
    return 0;
}

// True for NMT and SYNC, which are broadcast and carry no node id.
constexpr bool is_broadcast(CobFunction f) noexcept {
    return f == CobFunction::kNmt || f == CobFunction::kSync;
}

// Short stable name, e.g. "tpdo1", "sdo-request".
const char* to_string(CobFunction f) noexcept;

struct CobId {
    CobFunction function = CobFunction::kNmt;
    std::uint8_t node = 0;  // 0 for NMT and SYNC, else 1..127

    friend bool operator==(const CobId&, const CobId&) = default;
};

// COB-ID of `function` for `node`.
// Errors: kFieldOutOfRange "CobId.node" if node is not 0 for NMT/SYNC, or not
// 1..127 for every other function.
Result<std::uint16_t> make_cob_id(CobFunction function, std::uint8_t node) noexcept;

// Splits an 11-bit identifier into function code and node.
// Errors: kFieldOutOfRange "CobId" if id > 0x7FF or it is not in the
// predefined connection set (node 0 of a per-node function, 0x780..0x7FF, ...).
Result<CobId> decode_cob_id(std::uint32_t id) noexcept;

}  // namespace emask::protocol::canopen
