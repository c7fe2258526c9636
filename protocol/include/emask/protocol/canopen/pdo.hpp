// PDO mapping entries, communication parameters, and the emask default PDO
// mapping of the turntable drive with its payload codecs.
//
// emask default mapping (all little-endian, byte offsets in the payload):
//
//   PDO    COB-ID      type  len  payload
//   TPDO1  0x180+n     1     6    [0..1] statusword 0x6041 u16, [2..5] position actual 0x6064 i32
//   TPDO2  0x280+n     1     5    [0..3] velocity actual 0x606C i32, [4] modes of operation display 0x6061 i8
//   RPDO1  0x200+n     1     6    [0..1] controlword 0x6040 u16, [2..5] target velocity 0x60FF i32
//   RPDO2  0x300+n     1     6    [0..1] controlword 0x6040 u16, [2..5] target position 0x607A i32
//   TPDO3/4, RPDO3/4   disabled (COB-ID bit 31 set)
//
// Transmission type 1: TPDOs are sent on every SYNC; RPDOs are applied at the
// next SYNC, so a cycle is SYNC -> TPDOs -> master computes -> RPDO -> applied
// at the next SYNC. The master sends RPDO1 in profile velocity and RPDO2 in
// profile position / homing, never both in one cycle (both write 0x6040).
// RPDO2 carries the target with the controlword, so the PP set-point bit and
// its target always arrive together (a split target + bit 4 can make the drive
// use the old target).
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "emask/protocol/canopen/cob_id.hpp"
#include "emask/protocol/canopen/frame.hpp"
#include "emask/protocol/canopen/sdo_abort.hpp"
#include "emask/protocol/error.hpp"

namespace emask::protocol::canopen {

// ---------------------------------------------------------------- mapping ---

// One 0x16xx / 0x1Axx entry: index << 16 | sub << 8 | length in bits.
struct PdoMappingEntry {
    std::uint16_t index = 0;
    std::uint8_t sub = 0;
    std::uint8_t bits = 0;  // 1..64

    friend bool operator==(const PdoMappingEntry&, const PdoMappingEntry&) = default;
};

inline constexpr std::size_t kPdoMaxBits = 64;
inline constexpr std::size_t kPdoMaxEntries = 64;

constexpr std::uint32_t encode_mapping_entry(const PdoMappingEntry& e) noexcept {
    return (static_cast<std::uint32_t>(e.index) << 16) | (static_cast<std::uint32_t>(e.sub) << 8) | e.bits;
}

// Errors: kFieldOutOfRange "PdoMappingEntry.bits" (0 or > 64).
Result<PdoMappingEntry> decode_mapping_entry(std::uint32_t raw) noexcept;

// What a server answers to "sub0 = entries.size()": kNone, kMappingTooLong
// (0x06040042) if more than 64 entries or more than 64 bits in total, or
// kValueInvalid if an entry has 0 bits. (Whether each object is mappable is
// the dictionary's business: kNotMappable.)
SdoAbortCode check_mapping(std::span<const PdoMappingEntry> entries) noexcept;

// ----------------------------------------------- communication parameters ---

inline constexpr std::uint32_t kPdoCobIdInvalid = 1U << 31;   // PDO disabled
inline constexpr std::uint32_t kPdoCobIdNoRtr = 1U << 30;     // TPDO may not be requested by RTR
inline constexpr std::uint32_t kPdoCobIdExtended = 1U << 29;  // 29-bit id (not supported)

// Sub-index 1 of 0x14xx / 0x18xx.
struct PdoCobId {
    std::uint16_t can_id = 0;  // 11-bit identifier
    bool valid = true;         // bit 31 clear
    bool rtr_allowed = false;  // bit 30 clear

    friend bool operator==(const PdoCobId&, const PdoCobId&) = default;
};

// Errors: kFieldOutOfRange "PdoCobId.can_id" (> 0x7FF).
Result<std::uint32_t> encode_pdo_cob_id(const PdoCobId& cob_id) noexcept;

// Errors: kFieldOutOfRange "PdoCobId.extended" (bit 29 set);
//         kFieldOutOfRange "PdoCobId.can_id" (bits 11..28 set).
Result<PdoCobId> decode_pdo_cob_id(std::uint32_t raw) noexcept;

// Transmission types (sub-index 2).
namespace transmission_type {
inline constexpr std::uint8_t kSyncAcyclic = 0;   // on SYNC after an event
inline constexpr std::uint8_t kSyncEveryMin = 1;  // 1..240: every n-th SYNC
inline constexpr std::uint8_t kSyncEveryMax = 240;
inline constexpr std::uint8_t kRtrSync = 252;   // deprecated
inline constexpr std::uint8_t kRtrEvent = 253;  // deprecated
inline constexpr std::uint8_t kEventManufacturer = 254;
inline constexpr std::uint8_t kEventProfile = 255;
}  // namespace transmission_type

// Errors: kFieldOutOfRange "PdoCommParams.transmission_type" (241..251, reserved).
Result<std::uint8_t> check_transmission_type(std::uint8_t type) noexcept;

struct PdoCommParams {
    PdoCobId cob_id;
    std::uint8_t transmission_type = transmission_type::kSyncEveryMin;
    std::uint16_t inhibit_time_100us = 0;  // sub 3, TPDO only
    std::uint16_t event_timer_ms = 0;      // sub 5, 0 = off

    friend bool operator==(const PdoCommParams&, const PdoCommParams&) = default;
};

// ------------------------------------------------------ default mapping ---

enum class PdoDirection : std::uint8_t {
    kTransmit,  // TPDO: drive -> master
    kReceive,   // RPDO: master -> drive
};

inline constexpr std::size_t kPdoConfigMaxEntries = 4;

// One PDO of a mapping as data: where its objects live and what to write.
struct PdoConfig {
    PdoDirection direction = PdoDirection::kTransmit;
    std::uint8_t number = 1;  // 1..4
    std::uint8_t transmission_type = transmission_type::kSyncEveryMin;
    std::uint8_t entry_count = 0;
    std::array<PdoMappingEntry, kPdoConfigMaxEntries> entries{};

    constexpr std::uint16_t communication_index() const noexcept {
        return static_cast<std::uint16_t>((direction == PdoDirection::kTransmit ? 0x1800 : 0x1400) + number -
                                          1);
    }
    constexpr std::uint16_t mapping_index() const noexcept {
        return static_cast<std::uint16_t>((direction == PdoDirection::kTransmit ? 0x1A00 : 0x1600) + number -
                                          1);
    }
    // Predefined-connection-set function code of this PDO.
    constexpr CobFunction function() const noexcept {
        constexpr CobFunction tx[] = {CobFunction::kTpdo1, CobFunction::kTpdo2, CobFunction::kTpdo3,
                                      CobFunction::kTpdo4};
        constexpr CobFunction rx[] = {CobFunction::kRpdo1, CobFunction::kRpdo2, CobFunction::kRpdo3,
                                      CobFunction::kRpdo4};
        const unsigned i = (number >= 1 && number <= 4) ? number - 1U : 0U;
        return direction == PdoDirection::kTransmit ? tx[i] : rx[i];
    }
    constexpr std::span<const PdoMappingEntry> mapping() const noexcept {
        return {entries.data(), entry_count <= kPdoConfigMaxEntries ? entry_count : kPdoConfigMaxEntries};
    }
    // Payload length in bytes (entries are byte multiples in emask mappings).
    constexpr std::size_t payload_length() const noexcept {
        std::size_t bits = 0;
        for (const auto& e : mapping()) bits += e.bits;
        return bits / 8;
    }
};

namespace default_pdo {
inline constexpr PdoMappingEntry kStatusword{0x6041, 0, 16};
inline constexpr PdoMappingEntry kPositionActual{0x6064, 0, 32};
inline constexpr PdoMappingEntry kVelocityActual{0x606C, 0, 32};
inline constexpr PdoMappingEntry kModesDisplay{0x6061, 0, 8};
inline constexpr PdoMappingEntry kControlword{0x6040, 0, 16};
inline constexpr PdoMappingEntry kTargetVelocity{0x60FF, 0, 32};
inline constexpr PdoMappingEntry kTargetPosition{0x607A, 0, 32};

inline constexpr PdoConfig kTpdo1{PdoDirection::kTransmit, 1, 1, 2, {kStatusword, kPositionActual}};
inline constexpr PdoConfig kTpdo2{PdoDirection::kTransmit, 2, 1, 2, {kVelocityActual, kModesDisplay}};
inline constexpr PdoConfig kRpdo1{PdoDirection::kReceive, 1, 1, 2, {kControlword, kTargetVelocity}};
inline constexpr PdoConfig kRpdo2{PdoDirection::kReceive, 2, 1, 2, {kControlword, kTargetPosition}};

// Installed in this order by drive_setup_writes().
inline constexpr std::array<PdoConfig, 4> kAll{kTpdo1, kTpdo2, kRpdo1, kRpdo2};
}  // namespace default_pdo

// ------------------------------------------------------------- payloads ---

// TPDO1: statusword + position actual (6 bytes).
struct Tpdo1StatusPosition {
    std::uint16_t statusword = 0;
    std::int32_t position_actual_counts = 0;
    friend bool operator==(const Tpdo1StatusPosition&, const Tpdo1StatusPosition&) = default;
};

// TPDO2: velocity actual + modes of operation display (5 bytes).
struct Tpdo2VelocityMode {
    std::int32_t velocity_actual_counts_per_s = 0;
    std::int8_t mode_display = 0;  // 0x6061, any value (0 = no mode yet)
    friend bool operator==(const Tpdo2VelocityMode&, const Tpdo2VelocityMode&) = default;
};

// RPDO1: controlword + target velocity (6 bytes), profile velocity mode.
struct Rpdo1ControlVelocity {
    std::uint16_t controlword = 0;
    std::int32_t target_velocity_counts_per_s = 0;
    friend bool operator==(const Rpdo1ControlVelocity&, const Rpdo1ControlVelocity&) = default;
};

// RPDO2: controlword + target position (6 bytes), profile position / homing.
struct Rpdo2ControlPosition {
    std::uint16_t controlword = 0;
    std::int32_t target_position_counts = 0;
    friend bool operator==(const Rpdo2ControlPosition&, const Rpdo2ControlPosition&) = default;
};

// Encoders: frame 0x180/0x280/0x200/0x300 + node with the exact payload.
// Errors: kFieldOutOfRange "Pdo.node" (not 1..127).
Result<CanFrame> encode_tpdo1(std::uint8_t node, const Tpdo1StatusPosition& pdo) noexcept;
Result<CanFrame> encode_tpdo2(std::uint8_t node, const Tpdo2VelocityMode& pdo) noexcept;
Result<CanFrame> encode_rpdo1(std::uint8_t node, const Rpdo1ControlVelocity& pdo) noexcept;
Result<CanFrame> encode_rpdo2(std::uint8_t node, const Rpdo2ControlPosition& pdo) noexcept;

// Decoders. Errors: check_frame() errors; kFieldOutOfRange "Pdo.node";
// kFieldOutOfRange "Tpdo1.cob_id" etc. (id is not this PDO of `node`);
// kWrongLength "Tpdo1.len" etc. (len differs from the mapping: a shorter PDO is
// the EMCY 0x8210 case; a longer one means the drive runs another mapping).
Result<Tpdo1StatusPosition> decode_tpdo1(const CanFrame& frame, std::uint8_t node) noexcept;
Result<Tpdo2VelocityMode> decode_tpdo2(const CanFrame& frame, std::uint8_t node) noexcept;
Result<Rpdo1ControlVelocity> decode_rpdo1(const CanFrame& frame, std::uint8_t node) noexcept;
Result<Rpdo2ControlPosition> decode_rpdo2(const CanFrame& frame, std::uint8_t node) noexcept;

}  // namespace emask::protocol::canopen
