// The virtual drive's CiA 301 side: boot and NMT, the SDO server, SYNC with
// synchronous RPDOs and TPDOs, event-driven TPDOs, heartbeat producer and
// consumer, EMCY and the drive.* faults of the world.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "drive_core.hpp"
#include "emask/protocol/canopen/emcy.hpp"
#include "emask/protocol/canopen/nmt.hpp"
#include "emask/protocol/canopen/pdo.hpp"

namespace emask::sim {

namespace {

constexpr drivers::MonotonicUs kSdoServerTimeoutUs = 1'000'000;  // CANopenNode's default

TablePhysicsParams physics_params(const VirtualDriveOptions& o) {
    const double c = static_cast<double>(o.counts_per_turn) / 360.0;  // counts per degree
    TablePhysicsParams p;
    p.counts_per_turn = o.counts_per_turn;
    p.max_velocity_counts_per_s = o.max_velocity_deg_per_s * c;
    p.max_accel_counts_per_s2 = o.max_accel_deg_per_s2 * c;
    p.time_constant_s = o.velocity_time_constant_s;
    p.coast_decel_counts_per_s2 = o.coast_decel_deg_per_s2 * c;
    p.ripple_fraction = o.ripple_pct / 100.0;
    p.ripple_cycles_per_turn = o.ripple_cycles_per_turn;
    p.ripple_phase_rad = o.ripple_phase_deg * std::numbers::pi / 180.0;
    p.stutter_rate_per_s = o.stutter_rate_per_s;
    p.stutter_depth_fraction = o.stutter_depth_pct / 100.0;
    p.stutter_duration_s = o.stutter_duration_ms / 1000.0;
    return p;
}

}  // namespace

DriveCore::DriveCore(World& world, const VirtualDriveOptions& options)
    : world_(world),
      opt_(options),
      cpt_(static_cast<double>(options.counts_per_turn)),
      physics_(physics_params(options), world.derive_seed("drive"),
               options.initial_angle_deg * static_cast<double>(options.counts_per_turn) / 360.0) {
    sdo_.emplace(opt_.node_id, *this, sdo_buffer_);
    reset_communication_objects();
    reset_application_objects();
    p_ref_ = physics_.position_counts();
    p_target_ = p_ref_;
}

// ------------------------------------------------------------------ time ---

void DriveCore::tick(drivers::MonotonicUs now_us) {
    if (!powered_on_) {
        powered_on_ = true;
        physics_us_ = now_us;
        now_us_ = now_us;
        if (opt_.already_booted) {
            boot(now_us);
        } else {
            on_bus_ = false;
            boot_at_us_ = now_us + opt_.boot_delay_us;
        }
    }
    if (now_us < now_us_) return;  // time never runs backwards here
    now_us_ = now_us;
    advance(now_us);
    service_timers(now_us);
}

void DriveCore::on_frame(const co::CanFrame& frame, drivers::MonotonicUs t_us) {
    tick(t_us);            // physics up to the frame's bus time: SYNC samples at exactly t_us
    if (!on_bus_) return;  // booting or resetting: deaf
    if ((frame.can_id & (co::kCanEffFlag | co::kCanRtrFlag | co::kCanErrFlag)) != 0) return;
    const std::uint32_t id = frame.can_id & co::kCanSffMask;
    const std::uint32_t n = opt_.node_id;
    if (id == 0) {
        on_nmt(frame, t_us);
        return;
    }
    if (nmt_ == co::NmtState::kStopped) return;  // only NMT (and our heartbeat) in stopped
    if (id == (sync_cob_id_ & 0x7FFU)) {
        on_sync(t_us);
    } else if (id == 0x600U + n) {
        sdo_last_us_ = t_us;
        if (auto reply = sdo_->on_frame(frame)) send(*reply);
    } else if (id > 0x700U && id <= 0x77FU) {
        on_heartbeat(frame, t_us);
    } else {
        for (std::size_t i = 0; i < kPdoCount; ++i)
            if (rpdo_[i].valid() && id == rpdo_[i].can_id()) on_rpdo(i, frame, t_us);
    }
    service_timers(t_us);
}

// ------------------------------------------------------------ boot & NMT ---

void DriveCore::power_on_or_reset(drivers::MonotonicUs now_us, bool application, std::uint32_t delay_us) {
    on_bus_ = false;
    boot_at_us_ = now_us + delay_us;
    outbox_count_ = 0;
    if (application) {
        reset_application_objects();  // motor off: the table coasts
        p_ref_ = physics_.position_counts();
        p_target_ = p_ref_;
        v_ref_ = 0;
        encoder_offset_ = 0;
    }
    reset_communication_objects();
    sdo_.emplace(opt_.node_id, *this, sdo_buffer_);
}

void DriveCore::boot(drivers::MonotonicUs now_us) {
    // A drive that booted before the master never repeats its boot-up.
    const bool announce = !(first_boot_ && opt_.already_booted);
    first_boot_ = false;
    on_bus_ = true;
    boot_at_us_ = 0;
    if (announce) {
        if (auto f = co::encode_heartbeat({opt_.node_id, co::NmtState::kBootUp})) send(*f);
    }
    nmt_ = co::NmtState::kPreOperational;
    if (power_ == ds::PowerState::kNotReadyToSwitchOn) power_ = ds::PowerState::kSwitchOnDisabled;
    next_heartbeat_us_ = now_us + static_cast<drivers::MonotonicUs>(heartbeat_ms_) * 1000U;
}

void DriveCore::set_nmt(co::NmtState state, drivers::MonotonicUs now_us) {
    if (state == nmt_) return;
    nmt_ = state;
    if (state == co::NmtState::kOperational) {
        for (auto& p : tpdo_) {
            p.sync_count = 0;
            p.sent_once = false;
        }
    } else {
        for (auto& p : rpdo_) p.pending = false;
        outbox_count_ = 0;  // queued TPDOs die with the state
    }
    // CANopenNode sends a heartbeat at once on a state change.
    if (heartbeat_ms_ > 0) next_heartbeat_us_ = now_us;
}

void DriveCore::on_nmt(const co::CanFrame& frame, drivers::MonotonicUs t_us) {
    const auto msg = co::decode_nmt(frame);
    if (!msg || (msg->node != co::kNmtAllNodes && msg->node != opt_.node_id)) return;
    switch (msg->command) {
        case co::NmtCommand::kStart: set_nmt(co::NmtState::kOperational, t_us); break;
        case co::NmtCommand::kStop: set_nmt(co::NmtState::kStopped, t_us); break;
        case co::NmtCommand::kEnterPreOperational: set_nmt(co::NmtState::kPreOperational, t_us); break;
        case co::NmtCommand::kResetNode: power_on_or_reset(t_us, true, opt_.reset_delay_us); break;
        case co::NmtCommand::kResetCommunication: power_on_or_reset(t_us, false, opt_.reset_delay_us); break;
    }
}

// ------------------------------------------------------------------ PDOs ---

void DriveCore::on_sync(drivers::MonotonicUs t_us) {
    if (nmt_ != co::NmtState::kOperational) return;
    // Synchronous RPDOs received during the last cycle take effect now
    // (CANopenNode: RPDO processing, then TPDO processing, at each SYNC).
    for (std::size_t i = 0; i < kPdoCount; ++i) {
        PdoState& p = rpdo_[i];
        if (p.valid() && p.transmission_type <= co::transmission_type::kSyncEveryMax && p.pending) {
            p.pending = false;
            apply_rpdo(i, p.pending_data);
        }
    }
    // TPDO data is sampled now (position at the SYNC instant) and sent after
    // the drive's response time.
    drivers::MonotonicUs due = t_us + opt_.tpdo_delay_us;
    for (std::size_t i = 0; i < kPdoCount; ++i) {
        PdoState& p = tpdo_[i];
        if (!p.valid() || p.transmission_type > co::transmission_type::kSyncEveryMax) continue;
        bool send_now = false;
        if (p.transmission_type == co::transmission_type::kSyncAcyclic) {
            std::array<std::uint8_t, 8> data{};
            const std::uint8_t len = pack_tpdo(p, data);
            send_now = !p.sent_once || len != p.last_len || data != p.last_data;
        } else if (++p.sync_count >= p.transmission_type) {
            p.sync_count = 0;
            send_now = true;
        }
        if (send_now) {
            queue_tpdo(i, due);
            due += opt_.tpdo_gap_us;
        }
    }
}

std::uint8_t DriveCore::pack_tpdo(const PdoState& pdo, std::array<std::uint8_t, 8>& out) const noexcept {
    std::size_t offset = 0;
    for (std::size_t i = 0; i < pdo.map_count; ++i) {
        const std::uint32_t e = pdo.map[i];
        const auto index = static_cast<std::uint16_t>(e >> 16);
        const auto sub = static_cast<std::uint8_t>(e >> 8);
        const std::size_t bytes = (e & 0xFFU) / 8U;
        const bool dummy = index < 0x20 && sub == 0;
        const std::uint32_t v = dummy ? 0 : get(index, sub);
        for (std::size_t b = 0; b < bytes && offset < out.size(); ++b, ++offset)
            out[offset] = b < 4 ? static_cast<std::uint8_t>(v >> (8 * b)) : 0;
    }
    return static_cast<std::uint8_t>(offset);
}

void DriveCore::queue_tpdo(std::size_t n, drivers::MonotonicUs due_us) {
    PdoState& p = tpdo_[n];
    std::array<std::uint8_t, 8> data{};
    const std::uint8_t len = pack_tpdo(p, data);
    p.last_data = data;
    p.last_len = len;
    p.sent_once = true;
    p.last_send_us = due_us;
    auto frame = co::make_frame(p.can_id(), protocol::ByteSpan(data.data(), len));
    if (!frame) return;
    if (due_us <= now_us_) {
        send(*frame);
        ++tpdos_sent_;
        return;
    }
    if (outbox_count_ == outbox_.size()) return;  // cannot happen: at most 4 per SYNC, sent within µs
    outbox_[outbox_count_++] = Scheduled{due_us, *frame};
}

void DriveCore::on_rpdo(std::size_t n, const co::CanFrame& frame, drivers::MonotonicUs) {
    if (nmt_ != co::NmtState::kOperational) return;
    PdoState& p = rpdo_[n];
    const std::size_t expected = mapped_bytes(p);
    if (frame.len < expected) {  // CANopenNode: not processed, EMCY 0x8210 once
        if (!p.length_error) {
            p.length_error = true;
            error_register_ |= co::error_register::kGeneric | co::error_register::kCommunication;
            send_emcy(co::emcy_code::kPdoLength, error_register_);
        }
        return;
    }
    if (frame.len > expected && !p.length_error) {  // processed, but reported (0x8220)
        p.length_error = true;
        error_register_ |= co::error_register::kGeneric | co::error_register::kCommunication;
        send_emcy(co::emcy_code::kPdoLengthExceeded, error_register_);
    } else if (frame.len == expected) {
        p.length_error = false;
    }
    if (p.transmission_type <= co::transmission_type::kSyncEveryMax) {
        p.pending_data = frame.data;  // the newest before SYNC wins
        p.pending = true;
    } else {
        apply_rpdo(n, frame.data);
    }
}

void DriveCore::apply_rpdo(std::size_t n, const std::array<std::uint8_t, 8>& data) {
    const PdoState& p = rpdo_[n];
    std::size_t offset = 0;
    for (std::size_t i = 0; i < p.map_count; ++i) {
        const std::uint32_t e = p.map[i];
        const auto index = static_cast<std::uint16_t>(e >> 16);
        const auto sub = static_cast<std::uint8_t>(e >> 8);
        const std::size_t bytes = (e & 0xFFU) / 8U;
        std::uint32_t v = 0;
        for (std::size_t b = 0; b < bytes && b < 4 && offset + b < data.size(); ++b)
            v |= static_cast<std::uint32_t>(data[offset + b]) << (8 * b);
        offset += bytes;
        if (index < 0x20 && sub == 0) continue;  // dummy
        (void)put(index, sub, v);                // like CANopenNode, a refused value is dropped silently
    }
    if (cw_dirty_) process_controlword(cw_previous_);
}

// -------------------------------------------------------- timers & faults ---

void DriveCore::service_timers(drivers::MonotonicUs now_us) {
    if (!on_bus_) {
        if (boot_at_us_ != 0 && now_us >= boot_at_us_) boot(now_us);
        if (!on_bus_) return;
    }
    // Scheduled TPDOs, oldest first.
    std::size_t kept = 0;
    for (std::size_t i = 0; i < outbox_count_; ++i) {
        if (outbox_[i].due_us <= now_us) {
            send(outbox_[i].frame);
            ++tpdos_sent_;
        } else {
            outbox_[kept++] = outbox_[i];
        }
    }
    outbox_count_ = kept;

    if (heartbeat_ms_ > 0 && now_us >= next_heartbeat_us_) {
        if (!world_.faults.drive_heartbeat_stop.load()) {
            if (auto f = co::encode_heartbeat({opt_.node_id, nmt_})) {
                send(*f);
                ++heartbeats_sent_;
            }
        }
        const drivers::MonotonicUs period = static_cast<drivers::MonotonicUs>(heartbeat_ms_) * 1000U;
        next_heartbeat_us_ += period;
        if (next_heartbeat_us_ <= now_us) next_heartbeat_us_ = now_us + period;
    }

    const auto consumer = co::decode_heartbeat_consumer(consumer_entry_);
    if (consumer && consumer->node != 0 && consumer->time_ms != 0 && consumer_active_ &&
        !consumer_timed_out_ &&
        now_us - consumer_last_us_ > static_cast<drivers::MonotonicUs>(consumer->time_ms) * 1000U) {
        consumer_timed_out_ = true;
        error_register_ |= co::error_register::kGeneric | co::error_register::kCommunication;
        // 0x6007 abort connection: 1 fault, 2 disable voltage, 3 quick stop.
        if (power_ == ds::PowerState::kOperationEnabled && abort_connection_option_ == 1) {
            raise_fault(co::emcy_code::kHeartbeatError);
        } else {
            send_emcy(co::emcy_code::kHeartbeatError, error_register_);
            if (power_ == ds::PowerState::kOperationEnabled && abort_connection_option_ == 2)
                power_ = ds::PowerState::kSwitchOnDisabled;
            if (power_ == ds::PowerState::kOperationEnabled && abort_connection_option_ == 3)
                power_ = ds::PowerState::kQuickStopActive;
        }
        // 0x1029:1 communication error behaviour.
        if (comm_error_behaviour_ == 0 && nmt_ == co::NmtState::kOperational)
            set_nmt(co::NmtState::kPreOperational, now_us);
        else if (comm_error_behaviour_ == 2)
            set_nmt(co::NmtState::kStopped, now_us);
    }

    if (sdo_->busy() && now_us - sdo_last_us_ > kSdoServerTimeoutUs) {
        if (auto f = sdo_->on_timeout()) send(*f);
    }

    read_faults(now_us);

    // Event-driven TPDOs: on change (respecting the inhibit time) or by the event timer.
    if (nmt_ == co::NmtState::kOperational) {
        for (std::size_t i = 0; i < kPdoCount; ++i) {
            PdoState& p = tpdo_[i];
            if (!p.valid() || p.transmission_type < co::transmission_type::kEventManufacturer) continue;
            std::array<std::uint8_t, 8> data{};
            const std::uint8_t len = pack_tpdo(p, data);
            const bool changed = !p.sent_once || len != p.last_len || data != p.last_data;
            const drivers::MonotonicUs since = now_us - p.last_send_us;
            const bool inhibit_over =
                !p.sent_once || since >= static_cast<drivers::MonotonicUs>(p.inhibit_100us) * 100U;
            const bool timer_due = p.event_timer_ms != 0 && p.sent_once &&
                                   since >= static_cast<drivers::MonotonicUs>(p.event_timer_ms) * 1000U;
            if ((changed && inhibit_over) || timer_due) queue_tpdo(i, now_us);
        }
    }
}

void DriveCore::on_heartbeat(const co::CanFrame& frame, drivers::MonotonicUs t_us) {
    const auto hb = co::decode_heartbeat(frame);
    const auto consumer = co::decode_heartbeat_consumer(consumer_entry_);
    if (!hb || !consumer || consumer->node == 0 || consumer->time_ms == 0 || hb->node != consumer->node)
        return;
    if (hb->state == co::NmtState::kBootUp) {  // the master rebooted: wait for its first real heartbeat
        consumer_active_ = false;
        return;
    }
    consumer_active_ = true;
    consumer_last_us_ = t_us;
    consumer_timed_out_ = false;
}

void DriveCore::read_faults(drivers::MonotonicUs) {
    const std::uint32_t serial = world_.faults.drive_fault_serial.load();
    if (serial == fault_serial_seen_) return;
    fault_serial_seen_ = serial;
    const std::uint32_t code = world_.faults.drive_fault_code.load();
    if (code != 0) raise_fault(static_cast<std::uint16_t>(code));
}

void DriveCore::send(const co::CanFrame& frame) {
    if (send_) send_(frame);
}

void DriveCore::send_emcy(std::uint16_t code, std::uint8_t error_register) {
    if (!on_bus_ || nmt_ == co::NmtState::kStopped) return;  // EMCY is not sent in stopped
    if (auto f = co::encode_emcy({opt_.node_id, code, error_register, {}})) {
        send(*f);
        ++emcy_sent_;
    }
}

}  // namespace emask::sim
