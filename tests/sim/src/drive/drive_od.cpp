// The virtual drive's object dictionary: which objects exist, their types and
// access, their values, and the CiA 301 PDO remap rules as CANopenNode v4
// enforces them (301/CO_PDO.c). Table: docs/sim/drive.md.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "drive_core.hpp"
#include "emask/protocol/canopen/pdo.hpp"

namespace emask::sim {

namespace {

constexpr char kDeviceName[] = "emask-sim virtual CiA 402 drive";
constexpr std::uint32_t kDeviceType = 0x00020192;  // CiA 402, servo drive
constexpr std::uint32_t kSupportedModes = 0x25;    // PP, PV, HM

bool is_rpdo_comm(std::uint16_t i) { return i >= 0x1400 && i < 0x1400 + kPdoCount; }
bool is_rpdo_map(std::uint16_t i) { return i >= 0x1600 && i < 0x1600 + kPdoCount; }
bool is_tpdo_comm(std::uint16_t i) { return i >= 0x1800 && i < 0x1800 + kPdoCount; }
bool is_tpdo_map(std::uint16_t i) { return i >= 0x1A00 && i < 0x1A00 + kPdoCount; }

std::uint32_t u32_of(std::int32_t v) { return static_cast<std::uint32_t>(v); }
std::uint32_t u32_of(std::int16_t v) { return static_cast<std::uint16_t>(v); }
std::uint32_t u32_of(std::int8_t v) { return static_cast<std::uint8_t>(v); }

}  // namespace

// ------------------------------------------------------------- the table ---

DriveCore::ObjectInfo DriveCore::info(std::uint16_t index, std::uint8_t sub) const noexcept {
    constexpr ObjectInfo ro1{1, false, false, false}, ro4{4, false, false, false};
    constexpr ObjectInfo rw1{1, true, false, false}, rw2{2, true, false, false}, rw4{4, true, false, false};
    constexpr ObjectInfo none{};
    if (is_rpdo_comm(index) || is_tpdo_comm(index)) {
        switch (sub) {
            case 0: return ro1;
            case 1: return rw4;
            case 2: return rw1;
            case 3: return is_tpdo_comm(index) ? rw2 : none;
            case 5: return rw2;
            default: return none;
        }
    }
    if (is_rpdo_map(index) || is_tpdo_map(index)) {
        if (sub == 0) return rw1;
        return sub <= kMapEntries ? rw4 : none;
    }
    if (sub != 0) {
        switch (index) {
            case 0x1003: return sub <= error_history_.size() ? ro4 : none;
            case 0x1016: return sub == 1 ? rw4 : none;
            case 0x1018: return sub <= 4 ? ro4 : none;
            case 0x1029: return sub == 1 ? rw1 : none;
            case 0x608F: return sub <= 2 ? ro4 : none;
            case 0x6099: return sub <= 2 ? rw4 : none;
            default: return none;
        }
    }
    switch (index) {
        case 0x1000: return ro4;
        case 0x1001: return {1, false, true, false};
        case 0x1003: return rw1;
        case 0x1005: return rw4;
        case 0x1006: return rw4;
        case 0x1008: return {static_cast<std::uint8_t>(sizeof(kDeviceName) - 1), false, false, false};
        case 0x1016: return ro1;
        case 0x1017: return rw2;
        case 0x1018: return ro1;
        case 0x1029: return ro1;
        case 0x603F: return {2, false, true, false};
        case 0x6007: return rw2;
        case 0x6040: return {2, true, false, true};
        case 0x6041: return {2, false, true, false};
        case 0x605A: return rw2;
        case 0x6060: return {1, true, false, true};
        case 0x6061: return {1, false, true, false};
        case 0x6062: return {4, false, true, false};
        case 0x6064: return {4, false, true, false};
        case 0x6065: return rw4;
        case 0x6066: return rw2;
        case 0x6067: return rw4;
        case 0x6068: return rw2;
        case 0x606C: return {4, false, true, false};
        case 0x606D: return rw2;
        case 0x606E: return rw2;
        case 0x606F: return rw2;
        case 0x6070: return rw2;
        case 0x607A: return {4, true, false, true};
        case 0x607C: return rw4;
        case 0x6081: return {4, true, false, true};
        case 0x6083: return {4, true, false, true};
        case 0x6084: return {4, true, false, true};
        case 0x6085: return rw4;
        case 0x608F: return ro1;
        case 0x6098: return rw1;
        case 0x6099: return ro1;
        case 0x609A: return rw4;
        case 0x60F4: return {4, false, true, false};
        case 0x60F8: return rw4;
        case 0x60FF: return {4, true, false, true};
        case 0x6502: return ro4;
        default: return none;
    }
}

bool DriveCore::index_exists(std::uint16_t index) const noexcept { return info(index, 0).size != 0; }

std::uint32_t DriveCore::get(std::uint16_t index, std::uint8_t sub) const noexcept {
    const auto pdo_comm = [&](const PdoState& p, bool tpdo) -> std::uint32_t {
        switch (sub) {
            case 0: return 5;
            case 1: return p.cob_id;
            case 2: return p.transmission_type;
            case 3: return tpdo ? p.inhibit_100us : 0;
            case 5: return p.event_timer_ms;
            default: return 0;
        }
    };
    const auto pdo_map = [&](const PdoState& p) -> std::uint32_t {
        return sub == 0 ? p.map_count : p.map[sub - 1U];
    };
    if (is_rpdo_comm(index)) return pdo_comm(rpdo_[index - 0x1400U], false);
    if (is_tpdo_comm(index)) return pdo_comm(tpdo_[index - 0x1800U], true);
    if (is_rpdo_map(index)) return pdo_map(rpdo_[index - 0x1600U]);
    if (is_tpdo_map(index)) return pdo_map(tpdo_[index - 0x1A00U]);
    switch (index) {
        case 0x1000: return kDeviceType;
        case 0x1001: return error_register_;
        case 0x1003: return sub == 0 ? error_history_count_ : error_history_[sub - 1U];
        case 0x1005: return sync_cob_id_;
        case 0x1006: return cycle_period_us_;
        case 0x1016: return sub == 0 ? 1 : consumer_entry_;
        case 0x1017: return heartbeat_ms_;
        case 0x1018:
            switch (sub) {
                case 0: return 4;
                case 1: return opt_.vendor_id;
                case 2: return opt_.product_code;
                case 3: return opt_.revision;
                default: return opt_.serial;
            }
        case 0x1029: return sub == 0 ? 1 : comm_error_behaviour_;
        case 0x603F: return error_code_;
        case 0x6007: return u32_of(abort_connection_option_);
        case 0x6040: return controlword_;
        case 0x6041: return statusword();
        case 0x605A: return u32_of(quick_stop_option_);
        case 0x6060: return u32_of(mode_);
        case 0x6061: return u32_of(mode_display_);
        case 0x6062: return u32_of(static_cast<std::int32_t>(std::floor(p_ref_ - encoder_offset_)));
        case 0x6064: return u32_of(position_actual_counts());
        case 0x6065: return following_window_;
        case 0x6066: return following_timeout_ms_;
        case 0x6067: return position_window_;
        case 0x6068: return position_window_ms_;
        case 0x606C: return u32_of(static_cast<std::int32_t>(std::lround(physics_.velocity_counts_per_s())));
        case 0x606D: return velocity_window_;
        case 0x606E: return velocity_window_ms_;
        case 0x606F: return velocity_threshold_;
        case 0x6070: return velocity_threshold_ms_;
        case 0x607A: return u32_of(target_position_);
        case 0x607C: return u32_of(home_offset_);
        case 0x6081: return profile_velocity_;
        case 0x6083: return profile_accel_;
        case 0x6084: return profile_decel_;
        case 0x6085: return quick_stop_decel_;
        case 0x608F: return sub == 0 ? 2 : (sub == 1 ? opt_.counts_per_turn : 1);
        case 0x6098: return u32_of(homing_method_);
        case 0x6099: return sub == 0 ? 2 : (sub == 1 ? homing_speed_fast_ : homing_speed_slow_);
        case 0x609A: return homing_accel_;
        case 0x60F4:
            return u32_of(static_cast<std::int32_t>(std::lround(p_ref_ - physics_.position_counts())));
        case 0x60F8: return u32_of(max_slippage_);
        case 0x60FF: return u32_of(target_velocity_);
        case 0x6502: return kSupportedModes;
        default: return 0;
    }
}

// ------------------------------------------------------------- SDO access ---

co::SdoAbortCode DriveCore::read(std::uint16_t index, std::uint8_t sub, protocol::MutableByteSpan out,
                                 std::size_t& size) {
    const ObjectInfo oi = info(index, sub);
    if (oi.size == 0)
        return index_exists(index) ? co::SdoAbortCode::kNoSubIndex : co::SdoAbortCode::kObjectDoesNotExist;
    if (out.size() < oi.size) return co::SdoAbortCode::kOutOfMemory;
    size = oi.size;
    if (index == 0x1008) {  // VISIBLE_STRING, no terminator: segmented upload
        std::memcpy(out.data(), kDeviceName, oi.size);
        return co::SdoAbortCode::kNone;
    }
    const std::uint32_t v = get(index, sub);
    for (std::size_t i = 0; i < size; ++i) out[i] = static_cast<std::uint8_t>(v >> (8 * i));
    return co::SdoAbortCode::kNone;
}

co::SdoAbortCode DriveCore::write(std::uint16_t index, std::uint8_t sub, protocol::ByteSpan value) {
    const ObjectInfo oi = info(index, sub);
    if (oi.size == 0)
        return index_exists(index) ? co::SdoAbortCode::kNoSubIndex : co::SdoAbortCode::kObjectDoesNotExist;
    if (!oi.writable) return co::SdoAbortCode::kReadOnly;
    if (value.size() > oi.size) return co::SdoAbortCode::kLengthTooHigh;
    if (value.size() < oi.size) return co::SdoAbortCode::kLengthTooLow;
    std::uint32_t v = 0;
    for (std::size_t i = 0; i < value.size(); ++i) v |= static_cast<std::uint32_t>(value[i]) << (8 * i);
    const co::SdoAbortCode code = put(index, sub, v);
    if (cw_dirty_) process_controlword(cw_previous_);
    return code;
}

// ---------------------------------------------------------------- values ---

co::SdoAbortCode DriveCore::put(std::uint16_t index, std::uint8_t sub, std::uint32_t v) {
    using A = co::SdoAbortCode;
    if (is_rpdo_comm(index)) return put_pdo_comm(rpdo_[index - 0x1400U], false, sub, v);
    if (is_tpdo_comm(index)) return put_pdo_comm(tpdo_[index - 0x1800U], true, sub, v);
    if (is_rpdo_map(index)) return put_pdo_map(rpdo_[index - 0x1600U], false, sub, v);
    if (is_tpdo_map(index)) return put_pdo_map(tpdo_[index - 0x1A00U], true, sub, v);
    const auto i32 = static_cast<std::int32_t>(v);
    const auto i16 = static_cast<std::int16_t>(static_cast<std::uint16_t>(v));
    const auto i8 = static_cast<std::int8_t>(static_cast<std::uint8_t>(v));
    const auto u16 = static_cast<std::uint16_t>(v);
    switch (index) {
        case 0x1003:  // writing 0 clears the history; anything else is refused (CiA 301)
            if (v != 0) return A::kValueInvalid;
            error_history_count_ = 0;
            error_history_.fill(0);
            return A::kNone;
        case 0x1005:
            // We consume SYNC only (bit 30 = produce is refused); 11-bit ids only.
            if ((v & 0x40000000U) != 0 || (v & 0x3FFFF800U) != 0) return A::kValueInvalid;
            sync_cob_id_ = v;
            return A::kNone;
        case 0x1006: cycle_period_us_ = v; return A::kNone;
        case 0x1016: {
            const auto entry = co::decode_heartbeat_consumer(v);
            if (!entry) return A::kValueInvalid;
            consumer_entry_ = v;
            consumer_active_ = false;  // re-armed by the next heartbeat of that node (CANopenNode)
            consumer_timed_out_ = false;
            return A::kNone;
        }
        case 0x1017:
            heartbeat_ms_ = u16;
            next_heartbeat_us_ = now_us_ + static_cast<drivers::MonotonicUs>(u16) * 1000U;
            return A::kNone;
        case 0x1029:
            if (v > 2) return A::kValueInvalid;
            comm_error_behaviour_ = static_cast<std::uint8_t>(v);
            return A::kNone;
        case 0x6007:
            if (i16 < 0 || i16 > 3) return A::kValueInvalid;
            abort_connection_option_ = i16;
            return A::kNone;
        case 0x6040:
            if (!cw_dirty_) cw_previous_ = controlword_;
            cw_dirty_ = true;
            controlword_ = u16;
            return A::kNone;
        case 0x605A:
            if (i16 != 0 && i16 != 1 && i16 != 2 && i16 != 5 && i16 != 6) return A::kValueInvalid;
            quick_stop_option_ = i16;
            return A::kNone;
        case 0x6060:
            if (i8 != static_cast<std::int8_t>(ds::OperationMode::kProfilePosition) &&
                i8 != static_cast<std::int8_t>(ds::OperationMode::kProfileVelocity) &&
                i8 != static_cast<std::int8_t>(ds::OperationMode::kHoming))
                return A::kValueInvalid;
            if (i8 != mode_) pending_mode_change_ = true;
            mode_ = i8;
            return A::kNone;
        case 0x6065: following_window_ = v; return A::kNone;
        case 0x6066: following_timeout_ms_ = u16; return A::kNone;
        case 0x6067: position_window_ = v; return A::kNone;
        case 0x6068: position_window_ms_ = u16; return A::kNone;
        case 0x606D: velocity_window_ = u16; return A::kNone;
        case 0x606E: velocity_window_ms_ = u16; return A::kNone;
        case 0x606F: velocity_threshold_ = u16; return A::kNone;
        case 0x6070: velocity_threshold_ms_ = u16; return A::kNone;
        case 0x607A: target_position_ = i32; return A::kNone;
        case 0x607C: home_offset_ = i32; return A::kNone;
        case 0x6081:
        case 0x6083:
        case 0x6084:
        case 0x6085:
        case 0x609A: {
            if (v == 0) return A::kValueTooLow;  // a zero ramp would never move or never stop
            std::uint32_t* slot = index == 0x6081   ? &profile_velocity_
                                  : index == 0x6083 ? &profile_accel_
                                  : index == 0x6084 ? &profile_decel_
                                  : index == 0x6085 ? &quick_stop_decel_
                                                    : &homing_accel_;
            *slot = v;
            return A::kNone;
        }
        case 0x6098:
            // 19/20: home switch edge (docs/sim/drive.md "Homing"); 35/37: here.
            if (i8 != 19 && i8 != 20 && i8 != 35 && i8 != 37) return A::kValueInvalid;
            homing_method_ = i8;
            return A::kNone;
        case 0x6099:
            if (v == 0) return A::kValueTooLow;
            (sub == 1 ? homing_speed_fast_ : homing_speed_slow_) = v;
            return A::kNone;
        case 0x60F8: max_slippage_ = i32; return A::kNone;
        case 0x60FF: target_velocity_ = i32; return A::kNone;
        default: return A::kReadOnly;
    }
}

// ------------------------------------------------------ PDO remap rules ---

co::SdoAbortCode DriveCore::put_pdo_comm(PdoState& pdo, bool tpdo, std::uint8_t sub, std::uint32_t v) {
    using A = co::SdoAbortCode;
    switch (sub) {
        case 1: {
            const bool valid = (v & co::kPdoCobIdInvalid) == 0;
            const auto can_id = static_cast<std::uint16_t>(v & 0x7FFU);
            // CANopenNode: bits 11..29 zero; the id changes only while
            // invalid; id 0 and an empty mapping cannot be enabled.
            if ((v & 0x3FFFF800U) != 0 || (valid && pdo.valid() && can_id != pdo.can_id()) ||
                (valid && can_id == 0) || (valid && pdo.map_count == 0))
                return A::kValueInvalid;
            if (valid && !pdo.valid()) {
                pdo.sync_count = 0;
                pdo.sent_once = false;
                pdo.pending = false;
            }
            pdo.cob_id = v;
            return A::kNone;
        }
        case 2:
            if (v > co::transmission_type::kSyncEveryMax && v < co::transmission_type::kEventManufacturer)
                return A::kValueInvalid;
            pdo.transmission_type = static_cast<std::uint8_t>(v);
            pdo.sync_count = 0;
            return A::kNone;
        case 3:
            if (!tpdo) return A::kNoSubIndex;
            if (pdo.valid()) return A::kValueInvalid;  // CiA 301: only while the PDO is invalid
            pdo.inhibit_100us = static_cast<std::uint16_t>(v);
            return A::kNone;
        case 5: pdo.event_timer_ms = static_cast<std::uint16_t>(v); return A::kNone;
        default: return A::kNoSubIndex;
    }
}

co::SdoAbortCode DriveCore::check_map_entry(std::uint32_t entry, bool tpdo) const noexcept {
    using A = co::SdoAbortCode;
    const auto index = static_cast<std::uint16_t>(entry >> 16);
    const auto sub = static_cast<std::uint8_t>(entry >> 8);
    const auto bits = static_cast<std::uint8_t>(entry);
    if (bits / 8U > 8U) return A::kMappingTooLong;
    if (index < 0x20 && sub == 0) return (bits % 8U) == 0 ? A::kNone : A::kNotMappable;  // dummy entry
    const ObjectInfo oi = info(index, sub);
    if (oi.size == 0) return index_exists(index) ? A::kNoSubIndex : A::kObjectDoesNotExist;
    if (!(tpdo ? oi.tpdo : oi.rpdo) || (bits % 8U) != 0 || oi.size < bits / 8U) return A::kNotMappable;
    return A::kNone;
}

std::size_t DriveCore::mapped_bytes(const PdoState& pdo) const noexcept {
    std::size_t bytes = 0;
    for (std::size_t i = 0; i < pdo.map_count; ++i) bytes += (pdo.map[i] & 0xFFU) / 8U;
    return bytes;
}

co::SdoAbortCode DriveCore::put_pdo_map(PdoState& pdo, bool tpdo, std::uint8_t sub, std::uint32_t v) {
    using A = co::SdoAbortCode;
    // CANopenNode: the PDO must be invalid, and entries change only while sub0 = 0.
    if (pdo.valid() || (pdo.map_count != 0 && sub > 0)) return A::kValueInvalid;
    if (sub > 0) {
        if (const A code = check_map_entry(v, tpdo); code != A::kNone) return code;
        pdo.map[sub - 1U] = v;
        return A::kNone;
    }
    if (v > kMapEntries) return A::kValueInvalid;
    std::size_t bytes = 0;
    for (std::size_t i = 0; i < v; ++i) {
        if (check_map_entry(pdo.map[i], tpdo) != A::kNone) return A::kNotMappable;
        bytes += (pdo.map[i] & 0xFFU) / 8U;
    }
    if (bytes > 8) return A::kMappingTooLong;
    if (bytes == 0 && v > 0) return A::kValueInvalid;
    pdo.map_count = static_cast<std::uint8_t>(v);
    return A::kNone;
}

// --------------------------------------------------------------- defaults ---

void DriveCore::reset_communication_objects() {
    const std::uint32_t n = opt_.node_id;
    const auto pdo = [](std::uint32_t cob, std::uint16_t inhibit, std::initializer_list<std::uint32_t> map) {
        PdoState p;
        p.cob_id = cob;
        p.transmission_type = 255;
        p.inhibit_100us = inhibit;
        for (std::uint32_t e : map) p.map[p.map_count++] = e;
        return p;
    };
    // Vendor defaults of a typical CiA 402 drive, unlike the emask mapping:
    // event-driven PDOs, PDO3/4 of the RPDOs off, TPDO3/4 on with 10 ms inhibit.
    rpdo_[0] = pdo(0x200 + n, 0, {0x60400010});
    rpdo_[1] = pdo(0x300 + n, 0, {0x60400010, 0x60600008});
    rpdo_[2] = pdo(0x80000400U + n, 0, {0x60400010, 0x607A0020});
    rpdo_[3] = pdo(0x80000500U + n, 0, {0x60400010, 0x60FF0020});
    tpdo_[0] = pdo(0x40000180U + n, 0, {0x60410010});
    tpdo_[1] = pdo(0x40000280U + n, 0, {0x60410010, 0x60610008});
    tpdo_[2] = pdo(0x40000380U + n, 100, {0x60410010, 0x60640020});
    tpdo_[3] = pdo(0x40000480U + n, 100, {0x60410010, 0x606C0020});
    sync_cob_id_ = 0x80;
    cycle_period_us_ = 0;
    heartbeat_ms_ = opt_.default_heartbeat_ms;
    consumer_entry_ = 0;
    consumer_active_ = false;
    consumer_timed_out_ = false;
    comm_error_behaviour_ = 0;
    error_history_.fill(0);
    error_history_count_ = 0;
}

void DriveCore::reset_application_objects() {
    const auto c = [&](double deg) {
        return static_cast<std::uint32_t>(std::max(1.0, std::round(counts_from_deg(deg))));
    };
    const auto c16 = [&](double deg) {
        return static_cast<std::uint16_t>(std::min<std::uint32_t>(c(deg), 0xFFFF));
    };
    power_ = ds::PowerState::kNotReadyToSwitchOn;
    controlword_ = 0;
    cw_dirty_ = false;
    mode_ = 0;
    mode_display_ = 0;
    pending_mode_change_ = false;
    quick_stop_option_ = 2;
    abort_connection_option_ = 1;
    target_velocity_ = 0;
    target_position_ = 0;
    profile_velocity_ = c(30);
    profile_accel_ = c(std::min(90.0, opt_.max_accel_deg_per_s2));
    profile_decel_ = profile_accel_;
    quick_stop_decel_ = c(std::min(360.0, opt_.max_accel_deg_per_s2));
    following_window_ = c(1.0);
    following_timeout_ms_ = 200;
    position_window_ = c(0.01);
    position_window_ms_ = 10;
    velocity_window_ = c16(1.0);
    velocity_window_ms_ = 10;
    velocity_threshold_ = c16(0.2);
    velocity_threshold_ms_ = 10;
    max_slippage_ = static_cast<std::int32_t>(c(5.0));
    home_offset_ = 0;
    homing_method_ = 0;
    homing_speed_fast_ = c(10);
    homing_speed_slow_ = c(2);
    homing_accel_ = c(std::min(90.0, opt_.max_accel_deg_per_s2));
    error_code_ = 0;
    error_register_ = 0;
    homing_ = HomingPhase::kInterrupted;
    pp_active_ = false;
    pp_buffered_ = false;
    set_point_ack_ = false;
    following_error_ = false;
    following_error_s_ = 0;
    error_beyond_s_ = 0;
}

}  // namespace emask::sim
