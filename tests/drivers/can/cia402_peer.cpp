#include "cia402_peer.hpp"

#include <algorithm>
#include <cmath>

#include "emask/protocol/canopen/emcy.hpp"
#include "emask/protocol/canopen/pdo.hpp"

namespace emask::drivers::testing {

namespace co = emask::protocol::canopen;
using co::SdoAbortCode;

namespace {

std::uint16_t base_statusword(ds::PowerState s) {
    switch (s) {
        case ds::PowerState::kNotReadyToSwitchOn: return 0x0000;
        case ds::PowerState::kSwitchOnDisabled: return 0x0040;
        case ds::PowerState::kReadyToSwitchOn: return 0x0031;  // + voltage enabled
        case ds::PowerState::kSwitchedOn: return 0x0033;
        case ds::PowerState::kOperationEnabled: return 0x0037;
        case ds::PowerState::kQuickStopActive: return 0x0017;
        case ds::PowerState::kFaultReactionActive: return 0x000F;
        case ds::PowerState::kFault: return 0x0008;
    }
    return 0;
}

double ramp(double v, double target, double accel, double dt) {
    const double step = accel * dt;
    if (std::fabs(target - v) <= step) return target;
    return v + (target > v ? step : -step);
}

}  // namespace

Cia402Peer::Cia402Peer(MemoryCanNetwork& network, const PeerOptions& options)
    : network_(network),
      bus_(network.attach("drive")),
      opt_(options),
      server_(options.node, *this, sdo_buffer_),
      rng_(options.seed),
      booted_(options.booted),
      nmt_(options.booted ? options.initial_nmt : co::NmtState::kBootUp),
      power_(options.initial_power),
      mode_display_(options.initial_mode),
      position_(options.initial_position_counts) {
    reset_communication_objects();
    reset_application();
    if (power_ == ds::PowerState::kFault || power_ == ds::PowerState::kFaultReactionActive) {
        fault_active_ = true;
        fault_code_ = 0x5000;
        set(0x603F, 0, fault_code_);
    }
}

// ------------------------------------------------------- object dictionary ---

void Cia402Peer::define(std::uint16_t index, std::uint8_t sub, std::uint8_t size, std::uint32_t value,
                        bool writable, bool mappable) {
    od_[key(index, sub)] = Entry{value, size, writable, mappable};
}

void Cia402Peer::reset_communication_objects() {
    const std::uint32_t n = opt_.node;
    define(0x1000, 0, 4, opt_.device_type, false);
    define(0x1001, 0, 1, 0, false);
    define(0x1005, 0, 4, 0x80, true);
    define(0x1016, 0, 1, 1, false);
    define(0x1016, 1, 4, 0, true);
    define(0x1017, 0, 2, 0, true);
    for (std::uint16_t i = 0; i < 4; ++i) {
        // Drive defaults unlike emask's: PDO1 maps only the control/status word.
        define(0x1400 + i, 0, 1, 2, false);
        define(0x1400 + i, 1, 4, (0x200U + 0x100U * i + n) | (i > 0 ? 0x80000000U : 0), true);
        define(0x1400 + i, 2, 1, 255, true);
        define(0x1800 + i, 0, 1, 5, false);
        define(0x1800 + i, 1, 4, (0x180U + 0x100U * i + n) | (i > 0 ? 0x80000000U : 0) | 0x40000000U, true);
        define(0x1800 + i, 2, 1, 255, true);
        define(0x1800 + i, 3, 2, 0, true);
        define(0x1800 + i, 5, 2, 0, true);
        define(0x1600 + i, 0, 1, i == 0 ? 1 : 0, true);
        define(0x1A00 + i, 0, 1, i == 0 ? 1 : 0, true);
        for (std::uint8_t s = 1; s <= 8; ++s) {
            define(0x1600 + i, s, 4, (i == 0 && s == 1) ? 0x60400010U : 0, true);
            define(0x1A00 + i, s, 4, (i == 0 && s == 1) ? 0x60410010U : 0, true);
        }
    }
    erase_missing();
}

void Cia402Peer::reset_application() {
    define(0x603F, 0, 2, 0, false, true);
    define(0x6040, 0, 2, 0, true, true);
    define(0x6041, 0, 2, 0, false, true);
    define(0x605A, 0, 2, static_cast<std::uint16_t>(opt_.quick_stop_option), true);
    define(0x6060, 0, 1, static_cast<std::uint8_t>(opt_.initial_mode), true, true);
    define(0x6061, 0, 1, 0, false, true);
    define(0x6064, 0, 4, 0, false, true);
    define(0x606C, 0, 4, 0, false, true);
    define(0x607A, 0, 4, 0, true, true);
    define(0x6081, 0, 4, 10000, true);
    define(0x6083, 0, 4, 10000, true);
    define(0x6084, 0, 4, 10000, true);
    define(0x6098, 0, 1, 0, true);
    define(0x6099, 0, 1, 2, false);
    define(0x6099, 1, 4, 1000, true);
    define(0x6099, 2, 4, 100, true);
    define(0x609A, 0, 4, 1000, true);
    define(0x60FF, 0, 4, 0, true, true);
    define(0x6502, 0, 4, opt_.supported_modes, false);
    erase_missing();
}

void Cia402Peer::erase_missing() {
    if (opt_.missing_object == 0) return;
    for (auto it = od_.begin(); it != od_.end();) {
        if ((it->first >> 8) == opt_.missing_object)
            it = od_.erase(it);
        else
            ++it;
    }
}

std::uint32_t Cia402Peer::get(std::uint16_t index, std::uint8_t sub) const {
    switch (index) {
        case 0x6041: return statusword();
        case 0x6061: return static_cast<std::uint8_t>(mode_display_);
        case 0x6064: return static_cast<std::uint32_t>(reported_position());
        case 0x606C: return static_cast<std::uint32_t>(static_cast<std::int32_t>(std::lround(velocity_)));
        default: break;
    }
    const auto it = od_.find(key(index, sub));
    return it == od_.end() ? 0 : it->second.value;
}

void Cia402Peer::set(std::uint16_t index, std::uint8_t sub, std::uint32_t value) {
    const auto it = od_.find(key(index, sub));
    if (it != od_.end()) it->second.value = value;
}

std::uint32_t Cia402Peer::od_u32(std::uint16_t index, std::uint8_t sub) const { return get(index, sub); }

SdoAbortCode Cia402Peer::read(std::uint16_t index, std::uint8_t sub, protocol::MutableByteSpan out,
                              std::size_t& size) {
    const auto it = od_.find(key(index, sub));
    if (it == od_.end()) {
        return od_.lower_bound(key(index, 0)) != od_.end() &&
                       (od_.lower_bound(key(index, 0))->first >> 8) == index
                   ? SdoAbortCode::kNoSubIndex
                   : SdoAbortCode::kObjectDoesNotExist;
    }
    if (out.size() < it->second.size) return SdoAbortCode::kOutOfMemory;
    const std::uint32_t v = get(index, sub);
    size = it->second.size;
    for (std::size_t i = 0; i < size; ++i) out[i] = static_cast<std::uint8_t>(v >> (8 * i));
    return SdoAbortCode::kNone;
}

bool Cia402Peer::pdo_valid(std::uint16_t comm_index) const { return (get(comm_index, 1) & 0x80000000U) == 0; }

SdoAbortCode Cia402Peer::check_pdo_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value) {
    const bool comm = (index >= 0x1400 && index <= 0x1403) || (index >= 0x1800 && index <= 0x1803);
    const bool mapping = (index >= 0x1600 && index <= 0x1603) || (index >= 0x1A00 && index <= 0x1A03);
    if (!comm && !mapping) return SdoAbortCode::kNone;
    if (nmt_ != co::NmtState::kPreOperational) return SdoAbortCode::kDeviceState;  // remap in pre-op only
    if (comm) {
        if (sub == 1) {
            const std::uint32_t old = get(index, 1);
            const bool was_valid = (old & 0x80000000U) == 0;
            const bool valid = (value & 0x80000000U) == 0;
            if (was_valid && valid && (old & 0x7FF) != (value & 0x7FF)) return SdoAbortCode::kValueInvalid;
            const std::uint16_t map_index = static_cast<std::uint16_t>(index + 0x200);
            if (valid && get(map_index, 0) == 0) return SdoAbortCode::kValueInvalid;  // enabling an empty PDO
        }
        if (sub == 2 && !co::check_transmission_type(static_cast<std::uint8_t>(value)))
            return SdoAbortCode::kValueInvalid;
        return SdoAbortCode::kNone;
    }
    const std::uint16_t comm_index = static_cast<std::uint16_t>(index - 0x200);
    if (pdo_valid(comm_index)) return SdoAbortCode::kDeviceState;  // CANopenNode: invalidate first
    if (sub == 0) {
        if (value > 8) return SdoAbortCode::kMappingTooLong;
        std::vector<co::PdoMappingEntry> entries;
        for (std::uint8_t s = 1; s <= value; ++s) {
            const auto e = co::decode_mapping_entry(get(index, s));
            if (!e) return SdoAbortCode::kNotMappable;
            const auto it = od_.find(key(e->index, e->sub));
            if (it == od_.end() || !it->second.mappable || it->second.size * 8 != e->bits)
                return SdoAbortCode::kNotMappable;
            if (index < 0x1A00 && !it->second.writable)
                return SdoAbortCode::kNotMappable;  // RPDO: writable only
            entries.push_back(*e);
        }
        return co::check_mapping(entries);
    }
    if (get(index, 0) != 0) return SdoAbortCode::kDeviceState;  // set sub0 = 0 first
    return SdoAbortCode::kNone;
}

SdoAbortCode Cia402Peer::write(std::uint16_t index, std::uint8_t sub, protocol::ByteSpan value) {
    const auto it = od_.find(key(index, sub));
    if (it == od_.end()) {
        return od_.lower_bound(key(index, 0)) != od_.end() &&
                       (od_.lower_bound(key(index, 0))->first >> 8) == index
                   ? SdoAbortCode::kNoSubIndex
                   : SdoAbortCode::kObjectDoesNotExist;
    }
    if (!it->second.writable) return SdoAbortCode::kReadOnly;
    if (value.size() != it->second.size) return SdoAbortCode::kLengthMismatch;
    std::uint32_t v = 0;
    for (std::size_t i = 0; i < value.size(); ++i) v |= static_cast<std::uint32_t>(value[i]) << (8 * i);
    if (const SdoAbortCode c = check_pdo_write(index, sub, v); c != SdoAbortCode::kNone) return c;
    writes_.push_back({index, sub, v, value.size(), network_.now_us()});
    it->second.value = v;
    if (index == 0x6060) {
        pending_mode_ = static_cast<std::int8_t>(v);
        pending_mode_syncs_ = opt_.mode_change_syncs;
        if (opt_.mode_change_syncs < 0) pending_mode_.reset();  // never switches
    }
    if (index == 0x1017) next_heartbeat_us_ = network_.now_us();
    if (index == 0x1016) master_seen_ = false;
    return SdoAbortCode::kNone;
}

// -------------------------------------------------------------------- bus ---

void Cia402Peer::send(const CanFrame& frame) {
    if (!silent_) (void)bus_->send(frame);
}

void Cia402Peer::schedule(const CanFrame& frame, MonotonicUs at) { scheduled_.emplace_back(at, frame); }

void Cia402Peer::emit_emcy(std::uint16_t code, std::uint8_t error_register) {
    co::Emcy e;
    e.node = opt_.node;
    e.code = code;
    e.error_register = error_register;
    e.manufacturer = {0xDE, 0xAD, 0, 0, 0};
    if (auto f = co::encode_emcy(e)) send(*f);
}

void Cia402Peer::inject_fault(std::uint16_t code) {
    fault_active_ = true;
    fault_code_ = code;
    set(0x603F, 0, code);
    emit_emcy(code, co::error_register::kGeneric);
    if (power_ != ds::PowerState::kFault) {
        power_ = ds::PowerState::kFaultReactionActive;
        fault_reaction_until_us_ = network_.now_us() + 5'000;
    }
}

void Cia402Peer::reboot() {
    reset_communication_objects();
    reset_application();
    power_ = ds::PowerState::kSwitchOnDisabled;
    nmt_ = co::NmtState::kPreOperational;
    if (auto f = co::encode_heartbeat({opt_.node, co::NmtState::kBootUp})) send(*f);
}

void Cia402Peer::service() {
    const MonotonicUs now = network_.now_us();
    if (!booted_) {
        while (bus_->receive(0)) {
        }  // powered off: hears nothing
        if (now < opt_.boot_at_us) return;
        booted_ = true;
        nmt_ = co::NmtState::kPreOperational;
        if (auto f = co::encode_heartbeat({opt_.node, co::NmtState::kBootUp})) send(*f);
    }
    if (boot_up_at_ && now >= *boot_up_at_) {
        boot_up_at_.reset();
        nmt_ = co::NmtState::kPreOperational;
        if (auto f = co::encode_heartbeat({opt_.node, co::NmtState::kBootUp})) send(*f);
    }
    while (auto rx = bus_->receive(0)) on_frame(*rx);
    if (power_ == ds::PowerState::kFaultReactionActive && now >= fault_reaction_until_us_) {
        power_ = ds::PowerState::kFault;  // the drive's own fault reaction, independent of SYNC
        velocity_ = 0;
    }

    const std::uint32_t producer_ms = get(0x1017);
    if (producer_ms > 0 && !heartbeat_stopped_ && !silent_ && nmt_ != co::NmtState::kBootUp &&
        now >= next_heartbeat_us_) {
        if (auto f = co::encode_heartbeat({opt_.node, nmt_})) send(*f);
        last_heartbeat_us_ = now;
        next_heartbeat_us_ = now + producer_ms * 1000U;
    }
    const std::uint32_t consumer = get(0x1016, 1);
    const std::uint32_t consumer_ms = consumer & 0xFFFF;
    if (consumer_ms > 0 && master_seen_ && now - last_master_heartbeat_us_ > consumer_ms * 1000U) {
        master_seen_ = false;
        if (!fault_active_) inject_fault(co::emcy_code::kHeartbeatError);
    }
    while (!scheduled_.empty() && scheduled_.front().first <= now) {
        send(scheduled_.front().second);
        scheduled_.pop_front();
    }
}

void Cia402Peer::on_frame(const CanRx& rx) {
    if (rx.is_error()) return;
    const CanFrame& f = rx.frame;
    const std::uint32_t id = f.can_id;
    if (id == 0x000) {
        on_nmt(f);
        return;
    }
    if (nmt_ == co::NmtState::kBootUp) return;  // resetting
    if (id == 0x080 && nmt_ == co::NmtState::kOperational) {
        on_sync(rx.timestamp_us);
        return;
    }
    if (id == 0x600U + opt_.node) {
        if (opt_.answer_sdo &&
            (nmt_ == co::NmtState::kPreOperational || nmt_ == co::NmtState::kOperational)) {
            if (auto reply = server_.on_frame(f)) send(*reply);
        }
        return;
    }
    const std::uint32_t consumer = get(0x1016, 1);
    if (id == 0x700U + ((consumer >> 16) & 0xFF) && (consumer >> 16) != 0) {
        last_master_heartbeat_us_ = rx.timestamp_us;
        master_seen_ = true;
        return;
    }
    if (nmt_ != co::NmtState::kOperational) return;
    for (int n = 1; n <= 4; ++n) {
        const std::uint16_t comm = static_cast<std::uint16_t>(0x1400 + n - 1);
        if (pdo_valid(comm) && (get(comm, 1) & 0x7FF) == id) on_rpdo(n, f);
    }
}

void Cia402Peer::on_nmt(const CanFrame& frame) {
    const auto nmt = co::decode_nmt(frame);
    if (!nmt || (nmt->node != 0 && nmt->node != opt_.node)) return;
    switch (nmt->command) {
        case co::NmtCommand::kStart:
            if (nmt_ != co::NmtState::kBootUp) nmt_ = co::NmtState::kOperational;
            break;
        case co::NmtCommand::kStop: nmt_ = co::NmtState::kStopped; break;
        case co::NmtCommand::kEnterPreOperational:
            if (nmt_ != co::NmtState::kBootUp) nmt_ = co::NmtState::kPreOperational;
            break;
        case co::NmtCommand::kResetNode:
            reset_application();
            power_ = ds::PowerState::kSwitchOnDisabled;
            [[fallthrough]];
        case co::NmtCommand::kResetCommunication:
            reset_communication_objects();
            nmt_ = co::NmtState::kBootUp;
            boot_up_at_ = network_.now_us() + opt_.reset_boot_delay_us;
            break;
    }
}

void Cia402Peer::on_rpdo(int number, const CanFrame& frame) {
    const std::uint16_t map = static_cast<std::uint16_t>(0x1600 + number - 1);
    const std::uint32_t count = get(map, 0);
    std::size_t bytes = 0;
    std::vector<co::PdoMappingEntry> entries;
    for (std::uint8_t s = 1; s <= count; ++s) {
        const auto e = co::decode_mapping_entry(get(map, s));
        if (!e) return;
        entries.push_back(*e);
        bytes += e->bits / 8U;
    }
    if (frame.len != bytes) {
        ++pdo_length_errors_;
        emit_emcy(co::emcy_code::kPdoLength, co::error_register::kCommunication);
        return;
    }
    if (!pending_rpdo_) pending_rpdo_ = PendingRpdo{};
    std::size_t pos = 0;
    for (const auto& e : entries) {
        std::uint32_t v = 0;
        for (std::size_t i = 0; i < e.bits / 8U; ++i)
            v |= static_cast<std::uint32_t>(frame.data[pos + i]) << (8 * i);
        pos += e.bits / 8U;
        pending_rpdo_->values.emplace_back(key(e.index, e.sub), v);
        if (e.index == 0x607A) pending_rpdo_->has_target_position = true;
    }
    const std::uint32_t type = get(static_cast<std::uint16_t>(0x1400 + number - 1), 2);
    if (type > 240) {  // event-driven: applies at once
        for (const auto& [k, v] : pending_rpdo_->values) od_[k].value = v;
        controlword_ = static_cast<std::uint16_t>(get(0x6040));
        last_rpdo_had_target_ = pending_rpdo_->has_target_position;
        pending_rpdo_.reset();
    }
}

// ------------------------------------------------------------------ drive ---

std::uint16_t Cia402Peer::statusword() const {
    std::uint16_t sw = static_cast<std::uint16_t>(base_statusword(power_) | ds::sw::kRemote);
    switch (mode_display_) {
        case 3:  // PV
            if (target_reached_) sw |= ds::sw::kTargetReached;
            if (std::fabs(velocity_) < 1) sw |= ds::sw::kSpeedZero;
            break;
        case 1:  // PP
            if (target_reached_) sw |= ds::sw::kTargetReached;
            if (set_point_ack_) sw |= ds::sw::kSetPointAcknowledge;
            break;
        case 6:  // HM
            switch (homing_) {
                case Homing::kIdle: sw |= 0x0400; break;
                case Homing::kRunning: break;
                case Homing::kDone: sw |= 0x1400; break;
                case Homing::kError: sw |= 0x2400; break;
            }
            break;
        default: break;
    }
    return sw;
}

std::int32_t Cia402Peer::reported_position() const {
    const auto counts = static_cast<std::int64_t>(std::llround(position_));
    if (opt_.position_wraps_per_turn) {
        const auto m = static_cast<std::int64_t>(opt_.counts_per_turn);
        return static_cast<std::int32_t>(((counts % m) + m) % m);
    }
    return static_cast<std::int32_t>(static_cast<std::uint32_t>(static_cast<std::uint64_t>(counts)));
}

void Cia402Peer::on_sync(MonotonicUs t) {
    ++syncs_;
    const double dt = last_sync_us_ != 0 ? static_cast<double>(t - last_sync_us_) / 1e6 : 0;
    last_sync_us_ = t;
    prev_controlword_ = controlword_;
    last_rpdo_had_target_ = false;
    if (pending_rpdo_) {  // synchronous RPDOs take effect at this SYNC
        for (const auto& [k, v] : pending_rpdo_->values) od_[k].value = v;
        controlword_ = static_cast<std::uint16_t>(get(0x6040));
        last_rpdo_had_target_ = pending_rpdo_->has_target_position;
        pending_rpdo_.reset();
    }
    step_state_machine();
    if (pending_mode_ && --pending_mode_syncs_ <= 0) {
        mode_display_ = *pending_mode_;
        pending_mode_.reset();
        homing_ = Homing::kIdle;
        pp_moving_ = false;
    }
    step_motion(dt, t);
    send_tpdos(t);
}

void Cia402Peer::step_state_machine() {
    const std::uint16_t cw = controlword_;
    const std::uint16_t prev = prev_controlword_;
    const bool edge = ds::is_fault_reset_edge(prev, cw);
    const int low_before = low_syncs_;
    if (cw & ds::cw::kFaultReset)
        low_syncs_ = 0;
    else
        ++low_syncs_;

    if (power_ == ds::PowerState::kFaultReactionActive) return;  // ends by time (service)
    if (power_ == ds::PowerState::kFault) {
        if (edge) {
            ++reset_edges_;
            min_low_syncs_ = std::min(min_low_syncs_, low_before);
            if (!opt_.sticky_fault) {
                fault_active_ = false;
                fault_code_ = 0;
                set(0x603F, 0, 0);
                power_ = ds::PowerState::kSwitchOnDisabled;
                emit_emcy(co::emcy_code::kErrorReset, 0);
            }
        }
        return;
    }
    if (power_ == ds::PowerState::kNotReadyToSwitchOn) {
        power_ = ds::PowerState::kSwitchOnDisabled;
        return;
    }
    const ds::DriveCommand cmd = ds::decode_command(cw);
    const ds::PowerState before = power_;
    switch (power_) {
        case ds::PowerState::kSwitchOnDisabled:
            if (cmd == ds::DriveCommand::kShutdown) power_ = ds::PowerState::kReadyToSwitchOn;
            break;
        case ds::PowerState::kReadyToSwitchOn:
            if (cmd == ds::DriveCommand::kSwitchOn || cmd == ds::DriveCommand::kEnableOperation)
                power_ = ds::PowerState::kSwitchedOn;
            else if (cmd == ds::DriveCommand::kDisableVoltage || cmd == ds::DriveCommand::kQuickStop)
                power_ = ds::PowerState::kSwitchOnDisabled;
            break;
        case ds::PowerState::kSwitchedOn:
            if (cmd == ds::DriveCommand::kEnableOperation)
                power_ = ds::PowerState::kOperationEnabled;
            else if (cmd == ds::DriveCommand::kShutdown)
                power_ = ds::PowerState::kReadyToSwitchOn;
            else if (cmd == ds::DriveCommand::kDisableVoltage || cmd == ds::DriveCommand::kQuickStop)
                power_ = ds::PowerState::kSwitchOnDisabled;
            break;
        case ds::PowerState::kOperationEnabled:
            if (cmd == ds::DriveCommand::kSwitchOn || cmd == ds::DriveCommand::kDisableOperation)
                power_ = ds::PowerState::kSwitchedOn;
            else if (cmd == ds::DriveCommand::kShutdown)
                power_ = ds::PowerState::kReadyToSwitchOn;
            else if (cmd == ds::DriveCommand::kDisableVoltage)
                power_ = ds::PowerState::kSwitchOnDisabled;
            else if (cmd == ds::DriveCommand::kQuickStop)
                power_ = ds::PowerState::kQuickStopActive;
            break;
        case ds::PowerState::kQuickStopActive:
            if (cmd == ds::DriveCommand::kDisableVoltage)
                power_ = ds::PowerState::kSwitchOnDisabled;
            else if (cmd == ds::DriveCommand::kEnableOperation && opt_.quick_stop_option >= 5)
                power_ = ds::PowerState::kOperationEnabled;
            else if (opt_.quick_stop_option <= 4 && std::fabs(velocity_) < 1)
                power_ = ds::PowerState::kSwitchOnDisabled;
            break;
        default: break;
    }
    if (power_ == ds::PowerState::kOperationEnabled && before != power_) {
        ack_after_enable_syncs_ = opt_.ack_visible_after_enable;
        set_point_ack_ = ack_after_enable_syncs_ > 0;
    }
    if (power_ != ds::PowerState::kOperationEnabled) {
        pp_moving_ = false;
        if (homing_ == Homing::kRunning) homing_ = Homing::kIdle;
    }
}

void Cia402Peer::step_motion(double dt, MonotonicUs t) {
    if (script_) {
        const double p = script_(t);
        velocity_ = dt > 0 ? (p - position_) / dt : 0;
        position_ = p;
        target_reached_ = true;
        return;
    }
    const double accel = static_cast<double>(get(0x6083));
    const double decel = static_cast<double>(get(0x6084));
    if (power_ == ds::PowerState::kQuickStopActive) {
        velocity_ = ramp(velocity_, 0, decel, dt);
        position_ += velocity_ * dt;
        return;
    }
    if (power_ != ds::PowerState::kOperationEnabled) {
        velocity_ = 0;
        return;
    }
    const std::uint16_t cw = controlword_;
    const bool halt = (cw & ds::cw::kHalt) != 0;
    const bool bit4 = (cw & ds::cw::kModeBit4) != 0;
    const bool bit4_rose = bit4 && (prev_controlword_ & ds::cw::kModeBit4) == 0;
    switch (mode_display_) {
        case 3: {
            const double target = halt ? 0 : static_cast<double>(static_cast<std::int32_t>(get(0x60FF)));
            velocity_ = ramp(velocity_, target, std::fabs(target) > std::fabs(velocity_) ? accel : decel, dt);
            position_ += velocity_ * dt;
            target_reached_ = std::fabs(velocity_ - target) < 1;
            break;
        }
        case 1: {
            if (ack_after_enable_syncs_ > 0) {
                if (--ack_after_enable_syncs_ == 0) set_point_ack_ = false;
            } else {
                if (bit4_rose && !set_point_ack_) {
                    pp_target_ = static_cast<double>(static_cast<std::int32_t>(get(0x607A)));
                    set_points_.push_back({t, static_cast<std::int32_t>(get(0x607A)), last_rpdo_had_target_});
                    set_point_ack_ = true;
                    pp_moving_ = true;
                    target_reached_ = false;
                }
                if (!bit4) set_point_ack_ = false;
            }
            if (halt) {
                velocity_ = ramp(velocity_, 0, decel, dt);
                position_ += velocity_ * dt;
            } else if (pp_moving_) {
                const double speed = static_cast<double>(get(0x6081));
                const double dist = pp_target_ - position_;
                if (std::fabs(dist) <= speed * dt) {
                    position_ = pp_target_;
                    velocity_ = 0;
                    pp_moving_ = false;
                    target_reached_ = true;
                } else {
                    velocity_ = dist > 0 ? speed : -speed;
                    position_ += velocity_ * dt;
                }
            } else {
                velocity_ = 0;
            }
            break;
        }
        case 6: {
            if (bit4_rose && homing_ != Homing::kRunning) {
                homing_ = Homing::kRunning;
                homing_left_ = opt_.homing_syncs;
            }
            if (!bit4 && homing_ == Homing::kRunning) homing_ = Homing::kIdle;  // interrupted
            if (homing_ == Homing::kRunning) {
                velocity_ = halt ? 0 : static_cast<double>(get(0x6099, 1));
                position_ += velocity_ * dt;
                if (--homing_left_ <= 0) {
                    velocity_ = 0;
                    if (opt_.homing_fails) {
                        homing_ = Homing::kError;
                    } else {
                        position_ = opt_.home_position_counts;
                        homing_ = Homing::kDone;
                    }
                }
            } else {
                velocity_ = 0;
            }
            break;
        }
        default: velocity_ = 0; break;
    }
}

void Cia402Peer::send_tpdos(MonotonicUs t) {
    MonotonicUs at = t + opt_.tpdo_delay_us;
    if (opt_.tpdo_jitter_us > 0)
        at += std::uniform_int_distribution<std::uint32_t>(0, opt_.tpdo_jitter_us)(rng_);
    for (std::uint16_t i = 0; i < 4; ++i) {
        const std::uint16_t comm = static_cast<std::uint16_t>(0x1800 + i);
        if (!pdo_valid(comm)) continue;
        const std::uint32_t type = get(comm, 2);
        if (type < 1 || type > 240 || syncs_ % static_cast<int>(type) != 0) continue;
        CanFrame f{};
        f.can_id = get(comm, 1) & 0x7FF;
        const std::uint16_t map = static_cast<std::uint16_t>(0x1A00 + i);
        std::size_t pos = 0;
        for (std::uint8_t s = 1; s <= get(map, 0); ++s) {
            const auto e = co::decode_mapping_entry(get(map, s));
            if (!e) break;
            const std::uint32_t v = get(e->index, e->sub);
            for (std::size_t b = 0; b < e->bits / 8U && pos < 8; ++b)
                f.data[pos++] = static_cast<std::uint8_t>(v >> (8 * b));
        }
        f.len = static_cast<std::uint8_t>(pos);
        schedule(f, at);
        at += 10;  // TPDO2 right behind TPDO1
    }
}

}  // namespace emask::drivers::testing
