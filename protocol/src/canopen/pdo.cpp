#include "emask/protocol/canopen/pdo.hpp"

#include "emask/protocol/bytes.hpp"

namespace emask::protocol::canopen {
namespace {

template <typename Fill>
Result<CanFrame> encode_pdo(CobFunction function, std::uint8_t node, std::size_t length, Fill fill) noexcept {
    if (!is_valid_node_id(node)) return fail(ErrorCode::kFieldOutOfRange, "Pdo.node", kCanIdOffset);
    std::uint8_t payload[kCanMaxDataLength] = {};
    ByteWriter w(MutableByteSpan(payload, length));
    fill(w);
    return make_frame(base_id(function) + node, ByteSpan(payload, length));
}

Result<ByteSpan> check_pdo(const CanFrame& frame, CobFunction function, std::uint8_t node, std::size_t length,
                           const char* cob_field, const char* len_field) noexcept {
    auto id = check_frame(frame);
    if (!id) return id.error();
    if (!is_valid_node_id(node)) return fail(ErrorCode::kFieldOutOfRange, "Pdo.node", kCanIdOffset);
    if (*id != base_id(function) + node) return fail(ErrorCode::kFieldOutOfRange, cob_field, kCanIdOffset);
    if (frame.len != length) return fail(ErrorCode::kWrongLength, len_field, kCanLenOffset);
    return frame.payload();
}

}  // namespace

Result<PdoMappingEntry> decode_mapping_entry(std::uint32_t raw) noexcept {
    PdoMappingEntry e{static_cast<std::uint16_t>(raw >> 16), static_cast<std::uint8_t>(raw >> 8),
                      static_cast<std::uint8_t>(raw)};
    if (e.bits == 0 || e.bits > kPdoMaxBits)
        return fail(ErrorCode::kFieldOutOfRange, "PdoMappingEntry.bits", 0);
    return e;
}

SdoAbortCode check_mapping(std::span<const PdoMappingEntry> entries) noexcept {
    if (entries.size() > kPdoMaxEntries) return SdoAbortCode::kMappingTooLong;
    std::size_t bits = 0;
    for (const auto& e : entries) {
        if (e.bits == 0) return SdoAbortCode::kValueInvalid;
        bits += e.bits;
    }
    return bits > kPdoMaxBits ? SdoAbortCode::kMappingTooLong : SdoAbortCode::kNone;
}

Result<std::uint32_t> encode_pdo_cob_id(const PdoCobId& cob_id) noexcept {
    if (cob_id.can_id > kCanSffMask) return fail(ErrorCode::kFieldOutOfRange, "PdoCobId.can_id", 0);
    std::uint32_t raw = cob_id.can_id;
    if (!cob_id.valid) raw |= kPdoCobIdInvalid;
    if (!cob_id.rtr_allowed) raw |= kPdoCobIdNoRtr;
    return raw;
}

Result<PdoCobId> decode_pdo_cob_id(std::uint32_t raw) noexcept {
    if (raw & kPdoCobIdExtended) return fail(ErrorCode::kFieldOutOfRange, "PdoCobId.extended", 3);
    if (raw & 0x1FFFF800U) return fail(ErrorCode::kFieldOutOfRange, "PdoCobId.can_id", 1);
    return PdoCobId{static_cast<std::uint16_t>(raw & kCanSffMask), (raw & kPdoCobIdInvalid) == 0,
                    (raw & kPdoCobIdNoRtr) == 0};
}

Result<std::uint8_t> check_transmission_type(std::uint8_t type) noexcept {
    if (type > transmission_type::kSyncEveryMax && type < transmission_type::kRtrSync) {
        return fail(ErrorCode::kFieldOutOfRange, "PdoCommParams.transmission_type", 0);
    }
    return type;
}

Result<CanFrame> encode_tpdo1(std::uint8_t node, const Tpdo1StatusPosition& pdo) noexcept {
    return encode_pdo(CobFunction::kTpdo1, node, 6, [&](ByteWriter& w) {
        w.write(pdo.statusword);
        w.write(pdo.position_actual_counts);
    });
}

Result<CanFrame> encode_tpdo2(std::uint8_t node, const Tpdo2VelocityMode& pdo) noexcept {
    return encode_pdo(CobFunction::kTpdo2, node, 5, [&](ByteWriter& w) {
        w.write(pdo.velocity_actual_counts_per_s);
        w.write(pdo.mode_display);
    });
}

Result<CanFrame> encode_rpdo1(std::uint8_t node, const Rpdo1ControlVelocity& pdo) noexcept {
    return encode_pdo(CobFunction::kRpdo1, node, 6, [&](ByteWriter& w) {
        w.write(pdo.controlword);
        w.write(pdo.target_velocity_counts_per_s);
    });
}

Result<CanFrame> encode_rpdo2(std::uint8_t node, const Rpdo2ControlPosition& pdo) noexcept {
    return encode_pdo(CobFunction::kRpdo2, node, 6, [&](ByteWriter& w) {
        w.write(pdo.controlword);
        w.write(pdo.target_position_counts);
    });
}

Result<Tpdo1StatusPosition> decode_tpdo1(const CanFrame& frame, std::uint8_t node) noexcept {
    auto p = check_pdo(frame, CobFunction::kTpdo1, node, 6, "Tpdo1.cob_id", "Tpdo1.len");
    if (!p) return p.error();
    ByteReader r(*p);
    Tpdo1StatusPosition pdo;
    r.read(pdo.statusword);
    r.read(pdo.position_actual_counts);
    return pdo;
}

Result<Tpdo2VelocityMode> decode_tpdo2(const CanFrame& frame, std::uint8_t node) noexcept {
    auto p = check_pdo(frame, CobFunction::kTpdo2, node, 5, "Tpdo2.cob_id", "Tpdo2.len");
    if (!p) return p.error();
    ByteReader r(*p);
    Tpdo2VelocityMode pdo;
    r.read(pdo.velocity_actual_counts_per_s);
    r.read(pdo.mode_display);
    return pdo;
}

Result<Rpdo1ControlVelocity> decode_rpdo1(const CanFrame& frame, std::uint8_t node) noexcept {
    auto p = check_pdo(frame, CobFunction::kRpdo1, node, 6, "Rpdo1.cob_id", "Rpdo1.len");
    if (!p) return p.error();
    ByteReader r(*p);
    Rpdo1ControlVelocity pdo;
    r.read(pdo.controlword);
    r.read(pdo.target_velocity_counts_per_s);
    return pdo;
}

Result<Rpdo2ControlPosition> decode_rpdo2(const CanFrame& frame, std::uint8_t node) noexcept {
    auto p = check_pdo(frame, CobFunction::kRpdo2, node, 6, "Rpdo2.cob_id", "Rpdo2.len");
    if (!p) return p.error();
    ByteReader r(*p);
    Rpdo2ControlPosition pdo;
    r.read(pdo.controlword);
    r.read(pdo.target_position_counts);
    return pdo;
}

}  // namespace emask::protocol::canopen
