#include "emask/drivers/turntable_master.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <limits>

#include "emask/protocol/canopen/cob_id.hpp"
#include "emask/protocol/canopen/drive_setup.hpp"
#include "emask/protocol/canopen/emcy.hpp"
#include "emask/protocol/canopen/nmt.hpp"
#include "emask/protocol/canopen/objects.hpp"
#include "emask/protocol/canopen/pdo.hpp"
#include "emask/protocol/canopen/sync.hpp"
#include "emask/protocol/canopen/units.hpp"

namespace emask::drivers {

namespace co = emask::protocol::canopen;
namespace ds = emask::protocol::canopen::cia402;

namespace {

constexpr std::uint32_t kCia402DeviceProfile = 402;  // 0x1000 bits 0..15 of a drive
constexpr MonotonicUs kNever = std::numeric_limits<MonotonicUs>::max();
constexpr int kHomingTrustCycles = 2;         // statuswords from this many TPDOs after the edge are post-edge
constexpr int kHomingInterruptedCycles = 10;  // "interrupted" this long after the edge: it did not start

MonotonicUs ms(std::uint32_t v) noexcept { return static_cast<MonotonicUs>(v) * 1000U; }

bool is_mode(std::int8_t display, ds::OperationMode mode) noexcept {
    return display == static_cast<std::int8_t>(mode);
}

std::uint32_t load_u32(const std::array<std::uint8_t, 8>& b, std::size_t size) noexcept {
    std::uint32_t v = 0;
    for (std::size_t i = 0; i < size && i < 4; ++i) v |= static_cast<std::uint32_t>(b[i]) << (8 * i);
    return v;
}

}  // namespace

TurntableMaster::TurntableMaster(const TurntableConfig& config)
    : config_(config), history_(angle_history_config(config)), sdo_(config.node_id) {
    const std::uint32_t n = config_.node_id;
    filter_ids_ = {co::kSyncCobId, 0x080U + n, 0x180U + n, 0x280U + n, 0x580U + n, 0x700U + n};
    if (config_.pdo_timeout_us == 0) config_.pdo_timeout_us = 5 * config_.sync_period_us;
    if (config_.max_tpdo_latency_us == 0) config_.max_tpdo_latency_us = config_.sync_period_us / 2;
}

const EmcyRecord& TurntableMaster::emcy(std::size_t i) const noexcept {
    const std::size_t oldest = emcy_count_ < emcy_.size() ? 0 : emcy_next_;
    return emcy_[(oldest + i) % emcy_.size()];
}

bool TurntableMaster::settled() const noexcept {
    return st_.activity == TurntableActivity::kIdle || st_.activity == TurntableActivity::kSpinning;
}

// ------------------------------------------------------------- frames out ---

void TurntableMaster::emit(const CanFrame& frame) noexcept {
    if (out_count_ == out_.size()) {
        ++st_.outbox_overflows;
        return;
    }
    out_[(out_head_ + out_count_) % out_.size()] = frame;
    ++out_count_;
}

bool TurntableMaster::pop_frame(CanFrame& out) noexcept {
    if (out_count_ == 0) return false;
    out = out_[out_head_];
    out_head_ = (out_head_ + 1) % out_.size();
    --out_count_;
    return true;
}

MonotonicUs TurntableMaster::next_deadline_us() const noexcept {
    MonotonicUs d = kNever;
    const auto take = [&d](MonotonicUs t) { d = std::min(d, t); };
    if (heartbeat_producing_) take(next_heartbeat_us_);
    if (sync_running_) take(next_sync_us_);
    if (active_job_) take(sdo_deadline_us_);
    if (consumer_armed_) take(consumer_deadline_us_ + 1);
    if (st_.phase == TurntablePhase::kResetting || st_.phase == TurntablePhase::kStarting)
        take(phase_deadline_us_);
    if (st_.phase == TurntablePhase::kRunning) take(last_tpdo_us_ + config_.pdo_timeout_us + 1);
    return d;
}

// ----------------------------------------------------------------- faults ---

void TurntableMaster::fault(TurntableFault reason, MonotonicUs now, const char* format, ...) {
    if (st_.fault != TurntableFault::kNone) return;  // keep the first: it is the cause
    st_.fault = reason;
    st_.fault_us = now;
    va_list args;
    va_start(args, format);
    std::vsnprintf(st_.fault_message.data(), st_.fault_message.size(), format, args);
    va_end(args);
    // Stop motion. A drive that faulted itself is held with bit 7 low (ready
    // for a reset); otherwise it ramps down by quick stop.
    motion_ = Motion::kNone;
    halting_ = false;
    homing_cycles_ = -1;
    st_.activity = TurntableActivity::kIdle;
    if (target_ != PowerTarget::kNone) {
        const bool drive_side =
            reason == TurntableFault::kDriveFault || reason == TurntableFault::kFaultPersists;
        target_ = drive_side ? PowerTarget::kDisabled : PowerTarget::kQuickStop;
        target_since_us_ = now;
    }
}

void TurntableMaster::communication_failed() {
    const bool was_running = st_.phase == TurntablePhase::kRunning;
    // Best effort: one quick stop in case the drive still listens.
    if (was_running && target_ != PowerTarget::kNone) {
        const bool rpdo2 = is_mode(st_.mode_display, ds::OperationMode::kProfilePosition) ||
                           is_mode(st_.mode_display, ds::OperationMode::kHoming);
        send_rpdo(rpdo2, ds::make_controlword(ds::DriveCommand::kQuickStop, ds::cw::kHalt),
                  rpdo2 ? hold_target_counts_ : 0);
    }
    st_.phase = TurntablePhase::kFailed;
    // Silence: the drive's heartbeat consumer (0x1016) then reacts on its own.
    sync_running_ = false;
    heartbeat_producing_ = false;
    consumer_armed_ = false;
    if (active_job_) {
        if (auto step = sdo_.abort(co::SdoAbortCode::kGeneral); step.frame) emit(*step.frame);
        active_job_.reset();
    }
    job_count_ = 0;
    target_ = PowerTarget::kNone;
    enabled_reached_ = false;
    motion_ = Motion::kNone;
    st_.activity = TurntableActivity::kIdle;
}

void TurntableMaster::on_bus_error(const Status& status, MonotonicUs now) {
    ++st_.send_failures;
    if (status.code() != StatusCode::kDisconnected) return;
    if (st_.phase == TurntablePhase::kIdle || st_.phase == TurntablePhase::kFailed) return;
    fault(TurntableFault::kBusOff, now, "CAN bus unusable: %s", status.message().c_str());
    communication_failed();
}

void TurntableMaster::on_can_error(const CanError& error, MonotonicUs t) {
    if (!error.bus_off()) return;  // warnings and passive show in CanBus::state()
    if (st_.phase == TurntablePhase::kIdle || st_.phase == TurntablePhase::kFailed) return;
    fault(TurntableFault::kBusOff, t, "CAN controller went bus-off (%s)", describe(error).c_str());
    communication_failed();
}

// --------------------------------------------------------------- commands ---

Status TurntableMaster::start(MonotonicUs now) {
    switch (st_.phase) {
        case TurntablePhase::kIdle:
        case TurntablePhase::kFailed: break;
        default: return Status::ok();
    }
    job_count_ = 0;
    active_job_.reset();
    sdo_ = co::SdoClient(config_.node_id);
    consumer_armed_ = false;
    sync_running_ = false;
    sync_known_ = 0;
    st_.nmt_state.reset();
    st_.power_state.reset();
    st_.mode_display = 0;
    history_.clear();
    want_mode_.reset();
    mode_ready_ = false;
    heartbeat_producing_ = config_.master_heartbeat_ms > 0;
    next_heartbeat_us_ = now;
    tick(now);  // our heartbeat first: the drive is about to be told to watch it
    const co::NmtCommand cmd = config_.reset_communication_on_start ? co::NmtCommand::kResetCommunication
                                                                    : co::NmtCommand::kEnterPreOperational;
    if (auto f = co::encode_nmt({cmd, config_.node_id})) emit(*f);
    if (config_.reset_communication_on_start) {
        st_.phase = TurntablePhase::kResetting;
        phase_deadline_us_ = now + ms(config_.boot_timeout_ms) / 2;
    } else {
        begin_probe(now);
    }
    return Status::ok();
}

Status TurntableMaster::enable(MonotonicUs now) {
    st_.fault = TurntableFault::kNone;
    st_.fault_message[0] = '\0';
    if (Status s = start(now); !s) return s;
    reset_edges_ = 0;
    enabled_reached_ = false;
    motion_ = Motion::kNone;
    halting_ = false;
    hold_target_counts_ = st_.position_counts;
    set_target(PowerTarget::kEnabled, TurntableActivity::kEnabling, now);
    return Status::ok();
}

Status TurntableMaster::disable(MonotonicUs now) {
    if (st_.phase == TurntablePhase::kIdle || st_.phase == TurntablePhase::kFailed)
        return Status(StatusCode::kBadState, "turntable: not started");
    motion_ = Motion::kNone;
    halting_ = false;
    set_target(PowerTarget::kReady, TurntableActivity::kDisabling, now);
    return Status::ok();
}

Status TurntableMaster::quick_stop(MonotonicUs now) {
    if (st_.phase == TurntablePhase::kIdle || st_.phase == TurntablePhase::kFailed)
        return Status(StatusCode::kBadState, "turntable: not started");
    motion_ = Motion::kNone;
    halting_ = false;
    set_target(PowerTarget::kQuickStop, TurntableActivity::kQuickStopping, now);
    return Status::ok();
}

Status TurntableMaster::fault_reset(MonotonicUs now) {
    st_.fault = TurntableFault::kNone;
    st_.fault_message[0] = '\0';
    if (Status s = start(now); !s) return s;
    reset_edges_ = 0;
    enabled_reached_ = false;
    motion_ = Motion::kNone;
    halting_ = false;
    set_target(PowerTarget::kFaultReset, TurntableActivity::kFaultResetting, now);
    return Status::ok();
}

Status TurntableMaster::check_motion_allowed(ds::OperationMode mode, const char* what) const {
    if (st_.fault != TurntableFault::kNone)
        return Status(StatusCode::kBadState, std::string("turntable: cannot ") + what + ", faulted: " +
                                                 st_.fault_text() + " (enable or fault-reset first)");
    if (target_ != PowerTarget::kEnabled)
        return Status(StatusCode::kBadState,
                      std::string("turntable: cannot ") + what + ": not enabled (enable first)");
    if (st_.supported_modes && !ds::supports_mode(*st_.supported_modes, mode))
        return Status(StatusCode::kUnsupported, std::string("turntable: cannot ") + what +
                                                    ": the drive lacks mode " + ds::to_string(mode) +
                                                    " (0x6502)");
    return Status::ok();
}

Status TurntableMaster::spin(MonotonicUs now, double deg_per_s) {
    if (!std::isfinite(deg_per_s) || std::fabs(deg_per_s) > config_.max_velocity_deg_per_s) {
        char buf[128];
        std::snprintf(buf, sizeof buf, "turntable: spin %.3f deg/s exceeds max_velocity_deg_per_s = %.3f",
                      deg_per_s, config_.max_velocity_deg_per_s);
        return Status(StatusCode::kInvalidArgument, buf);
    }
    if (Status s = check_motion_allowed(ds::OperationMode::kProfileVelocity, "spin"); !s) return s;
    spin_counts_per_s_ = deg_to_counts_clamped(deg_per_s);
    motion_ = Motion::kVelocity;
    halting_ = false;
    motion_since_us_ = now;
    request_mode(ds::OperationMode::kProfileVelocity, now);
    st_.activity = mode_ready_ ? TurntableActivity::kSpinning : TurntableActivity::kChangingMode;
    return Status::ok();
}

Status TurntableMaster::move_to(MonotonicUs now, double deg) {
    const auto counts = co::deg_to_counts(deg, config_.counts_per_turn);
    if (!counts) {
        char buf[128];
        std::snprintf(buf, sizeof buf, "turntable: goto %.3f deg: not a position the drive can count to",
                      deg);
        return Status(StatusCode::kInvalidArgument, buf);
    }
    if (Status s = check_motion_allowed(ds::OperationMode::kProfilePosition, "goto"); !s) return s;
    move_target_counts_ = *counts;
    motion_ = Motion::kPosition;
    halting_ = false;
    set_point_taken_ = false;
    motion_since_us_ = now;
    request_mode(ds::OperationMode::kProfilePosition, now);
    st_.activity = mode_ready_ ? TurntableActivity::kMoving : TurntableActivity::kChangingMode;
    return Status::ok();
}

Status TurntableMaster::home(MonotonicUs now) {
    if (Status s = check_motion_allowed(ds::OperationMode::kHoming, "home"); !s) return s;
    const auto speed =
        static_cast<std::uint32_t>(std::max(1, deg_to_counts_clamped(config_.homing_speed_deg_per_s)));
    const auto zero =
        static_cast<std::uint32_t>(std::max(1, deg_to_counts_clamped(config_.homing_zero_speed_deg_per_s)));
    const auto accel =
        static_cast<std::uint32_t>(std::max(1, deg_to_counts_clamped(config_.acceleration_deg_per_s2)));
    queue_write(co::od::kHomingMethod, 0, 1, static_cast<std::uint8_t>(config_.homing_method),
                JobTag::kHomingParam);
    queue_write(co::od::kHomingSpeeds, co::od::homing_speeds_sub::kSwitchSearch, 4, speed,
                JobTag::kHomingParam);
    queue_write(co::od::kHomingSpeeds, co::od::homing_speeds_sub::kZeroSearch, 4, zero, JobTag::kHomingParam);
    queue_write(co::od::kHomingAcceleration, 0, 4, accel, JobTag::kHomingParam, /*optional=*/true);
    homing_params_pending_ = true;
    motion_ = Motion::kHoming;
    halting_ = false;
    homing_cycles_ = -1;
    motion_since_us_ = now;
    st_.homed = false;
    request_mode(ds::OperationMode::kHoming, now);
    st_.activity = TurntableActivity::kChangingMode;
    pump_sdo(now);
    return Status::ok();
}

Status TurntableMaster::stop(MonotonicUs now) {
    if (target_ != PowerTarget::kEnabled)
        return Status(StatusCode::kBadState, "turntable: cannot stop: not enabled");
    if (motion_ == Motion::kNone) return Status::ok();
    halting_ = true;
    motion_since_us_ = now;
    st_.activity = TurntableActivity::kStopping;
    return Status::ok();
}

void TurntableMaster::set_target(PowerTarget target, TurntableActivity activity, MonotonicUs now) {
    target_ = target;
    target_since_us_ = now;
    st_.activity = activity;
}

std::int32_t TurntableMaster::deg_to_counts_clamped(double deg) const noexcept {
    const double c = std::round(deg * static_cast<double>(config_.counts_per_turn) / 360.0);
    if (!(c > static_cast<double>(std::numeric_limits<std::int32_t>::min())))
        return std::numeric_limits<std::int32_t>::min();
    if (c >= static_cast<double>(std::numeric_limits<std::int32_t>::max()))
        return std::numeric_limits<std::int32_t>::max();
    return static_cast<std::int32_t>(c);
}

void TurntableMaster::request_mode(ds::OperationMode mode, MonotonicUs now) {
    want_mode_ = mode;
    mode_write_acked_ = false;
    mode_since_us_ = now;
    mode_ready_ = is_mode(st_.mode_display, mode);
    if (!mode_ready_)
        queue_write(co::od::kModesOfOperation, 0, 1,
                    static_cast<std::uint8_t>(static_cast<std::int8_t>(mode)), JobTag::kModeWrite);
    pump_sdo(now);
}

// ---------------------------------------------------------------- bring-up ---

void TurntableMaster::begin_probe(MonotonicUs now) {
    st_.phase = TurntablePhase::kProbing;
    phase_deadline_us_ = now + ms(config_.boot_timeout_ms);
    SdoJob probe;
    probe.read = true;
    probe.index = co::od::kDeviceType;
    probe.tag = JobTag::kProbe;
    queue_job(probe);
    pump_sdo(now);
}

void TurntableMaster::begin_configuration(MonotonicUs now) {
    st_.phase = TurntablePhase::kConfiguring;
    SdoJob modes;
    modes.read = true;
    modes.index = co::od::kSupportedDriveModes;
    modes.optional = true;
    modes.tag = JobTag::kSupportedModes;
    queue_job(modes);

    co::DriveSetupParams params;
    params.drive_node = config_.node_id;
    params.master_node = config_.master_node_id;
    params.drive_heartbeat_ms = config_.drive_heartbeat_ms;
    params.master_heartbeat_ms = config_.master_heartbeat_ms;
    params.master_timeout_ms = config_.master_timeout_ms;
    const auto writes = co::drive_setup_writes(params);
    if (!writes) {  // validate() rules this out; report rather than assume
        fault(TurntableFault::kSdoAbort, now, "drive setup refused: %s", writes.error().message().c_str());
        communication_failed();
        return;
    }
    for (const co::SdoWrite& w : *writes)
        queue_write(w.index, w.sub, w.size, w.value, JobTag::kSetup, w.optional);

    const auto accel =
        static_cast<std::uint32_t>(std::max(1, deg_to_counts_clamped(config_.acceleration_deg_per_s2)));
    const auto velocity =
        static_cast<std::uint32_t>(std::max(1, deg_to_counts_clamped(config_.profile_velocity_deg_per_s)));
    queue_write(co::od::kProfileAcceleration, 0, 4, accel, JobTag::kParam);
    queue_write(co::od::kProfileDeceleration, 0, 4, accel, JobTag::kParam);
    queue_write(co::od::kProfileVelocity, 0, 4, velocity, JobTag::kParam);
    pump_sdo(now);
}

void TurntableMaster::finish_configuration(MonotonicUs now) {
    sync_running_ = true;
    next_sync_us_ = now;
    if (auto f = co::encode_nmt({co::NmtCommand::kStart, config_.node_id})) emit(*f);
    st_.phase = TurntablePhase::kStarting;
    phase_deadline_us_ = now + ms(config_.boot_timeout_ms);
    last_tpdo_us_ = now;
}

// --------------------------------------------------------------------- SDO ---

bool TurntableMaster::queue_job(const SdoJob& job, bool front) {
    if (job_count_ == jobs_.size()) return false;
    if (front) {
        job_head_ = (job_head_ + jobs_.size() - 1) % jobs_.size();
        jobs_[job_head_] = job;
    } else {
        jobs_[(job_head_ + job_count_) % jobs_.size()] = job;
    }
    ++job_count_;
    return true;
}

void TurntableMaster::queue_write(std::uint16_t index, std::uint8_t sub, std::uint8_t size,
                                  std::uint32_t value, JobTag tag, bool optional) {
    SdoJob job;
    job.index = index;
    job.sub = sub;
    job.size = size;
    for (std::size_t i = 0; i < 4; ++i) job.value[i] = static_cast<std::uint8_t>(value >> (8 * i));
    job.optional = optional;
    job.tag = tag;
    if (!queue_job(job)) ++st_.outbox_overflows;
}

void TurntableMaster::pump_sdo(MonotonicUs now) {
    if (active_job_ || job_count_ == 0) return;
    // The download source must outlive the transfer: it is active_job_'s bytes.
    active_job_ = jobs_[job_head_];
    job_head_ = (job_head_ + 1) % jobs_.size();
    --job_count_;
    const SdoJob& job = *active_job_;
    auto frame =
        job.read ? sdo_.start_upload(job.index, job.sub, sdo_buffer_)
                 : sdo_.start_download(job.index, job.sub, protocol::ByteSpan(job.value.data(), job.size));
    if (!frame) {
        const std::uint16_t index = job.index;
        const std::uint8_t sub = job.sub;
        active_job_.reset();
        fault(TurntableFault::kSdoAbort, now, "SDO 0x%04X:%u to node %u not sendable: %s", index, sub,
              config_.node_id, frame.error().message().c_str());
        return;
    }
    emit(*frame);
    sdo_deadline_us_ = now + ms(config_.sdo_timeout_ms);
}

void TurntableMaster::on_sdo_frame(const CanFrame& frame, MonotonicUs now) {
    if (!active_job_) return;
    const co::SdoStep step = sdo_.on_frame(frame);
    switch (step.status) {
        case co::SdoStatus::kIgnored: return;
        case co::SdoStatus::kSend:
            if (step.frame) emit(*step.frame);
            sdo_deadline_us_ = now + ms(config_.sdo_timeout_ms);
            return;
        case co::SdoStatus::kDone: {
            const SdoJob job = *active_job_;
            active_job_.reset();
            on_job_done(job, step.size, now);
            break;
        }
        case co::SdoStatus::kAborted: {
            if (step.frame) emit(*step.frame);
            const SdoJob job = *active_job_;
            active_job_.reset();
            on_job_failed(job, step.abort_code, false, now);
            break;
        }
    }
    pump_sdo(now);
}

void TurntableMaster::on_job_done(const SdoJob& job, std::size_t size, MonotonicUs now) {
    switch (job.tag) {
        case JobTag::kProbe: {
            st_.device_type = load_u32(sdo_buffer_, size);
            if ((st_.device_type & 0xFFFFU) != kCia402DeviceProfile) {
                fault(TurntableFault::kNotADrive, now,
                      "node %u is not a CiA 402 drive (device type 0x1000 = 0x%08X; is turntable.node_id "
                      "right?)",
                      config_.node_id, st_.device_type);
                communication_failed();
                return;
            }
            begin_configuration(now);
            return;
        }
        case JobTag::kSupportedModes: st_.supported_modes = load_u32(sdo_buffer_, size); break;
        case JobTag::kSetup:
            if (job.index == co::od::kProducerHeartbeatTime && config_.drive_heartbeat_ms > 0) {
                consumer_armed_ = true;
                consumer_deadline_us_ = now + ms(config_.heartbeat_timeout_ms);
            }
            break;
        case JobTag::kParam: break;
        case JobTag::kModeWrite:
            mode_write_acked_ = true;
            mode_since_us_ = now;
            break;
        case JobTag::kHomingParam: {
            bool more = false;
            for (std::size_t i = 0; i < job_count_; ++i)
                more = more || jobs_[(job_head_ + i) % jobs_.size()].tag == JobTag::kHomingParam;
            if (!more) homing_params_pending_ = false;
            break;
        }
    }
    if (st_.phase == TurntablePhase::kConfiguring && job_count_ == 0) finish_configuration(now);
}

void TurntableMaster::on_job_failed(const SdoJob& job, co::SdoAbortCode code, bool timeout, MonotonicUs now) {
    if (job.tag == JobTag::kProbe && timeout) {
        if (now < phase_deadline_us_) {  // not up yet (or booting): ask again
            queue_job(job, true);
            pump_sdo(now);
            return;
        }
        fault(
            TurntableFault::kNoResponse, now,
            "node %u does not answer SDO (0x1000) within %u ms: is it powered, are turntable.node_id and the "
            "bitrate right?",
            config_.node_id, config_.boot_timeout_ms);
        communication_failed();
        return;
    }
    const bool missing =
        code == co::SdoAbortCode::kObjectDoesNotExist || code == co::SdoAbortCode::kNoSubIndex;
    if (!timeout && job.optional && (missing || job.tag == JobTag::kSupportedModes)) {
        if (job.tag == JobTag::kHomingParam)
            on_job_done(job, 0, now);
        else if (st_.phase == TurntablePhase::kConfiguring && job_count_ == 0)
            finish_configuration(now);
        return;
    }
    if (timeout && job.attempt < config_.sdo_retries) {
        SdoJob again = job;
        ++again.attempt;
        queue_job(again, true);
        pump_sdo(now);
        return;
    }
    st_.sdo_index = job.index;
    st_.sdo_sub = job.sub;
    if (timeout) {
        fault(TurntableFault::kSdoTimeout, now, "node %u did not answer SDO %s 0x%04X:%u within %u ms",
              config_.node_id, job.read ? "read" : "write", job.index, job.sub, config_.sdo_timeout_ms);
    } else {
        st_.sdo_abort_code = co::to_u32(code);
        fault(TurntableFault::kSdoAbort, now, "node %u refused SDO %s 0x%04X:%u: abort 0x%08X (%s)",
              config_.node_id, job.read ? "read" : "write", job.index, job.sub, co::to_u32(code),
              co::to_string(code));
    }
    job_count_ = 0;
    if (st_.phase != TurntablePhase::kRunning) communication_failed();
}

// ---------------------------------------------------------------- received ---

void TurntableMaster::on_rx(const CanRx& rx) {
    const MonotonicUs t = rx.timestamp_us;
    if (rx.error) {
        on_can_error(*rx.error, t);
        return;
    }
    const std::uint32_t id = rx.frame.can_id;
    if ((id & (kCanEffFlag | kCanRtrFlag | kCanErrFlag)) != 0) return;
    if (rx.own) {
        // Our SYNC as the controller sent it: a better time of the drive's
        // sampling than our send call, which precedes queueing and arbitration.
        if (id == co::kSyncCobId && sync_known_ > 0) {
            MonotonicUs& newest = sync_times_[sync_index_];
            if (t >= newest && t - newest < config_.sync_period_us) newest = t;
        }
        return;
    }
    const std::uint32_t n = config_.node_id;
    if (id == 0x700U + n)
        on_heartbeat(rx.frame, t);
    else if (id == 0x080U + n)
        on_emcy(rx.frame, t);
    else if (id == 0x580U + n)
        on_sdo_frame(rx.frame, t);
    else if (id == 0x180U + n)
        on_tpdo1(rx.frame, t);
    else if (id == 0x280U + n)
        on_tpdo2(rx.frame, t);
}

void TurntableMaster::on_heartbeat(const CanFrame& frame, MonotonicUs t) {
    const auto hb = co::decode_heartbeat(frame);
    if (!hb) return;
    st_.nmt_state = hb->state;
    if (consumer_armed_) consumer_deadline_us_ = t + ms(config_.heartbeat_timeout_ms);
    if (hb->state == co::NmtState::kBootUp) {
        switch (st_.phase) {
            case TurntablePhase::kResetting: begin_probe(t); return;
            case TurntablePhase::kConfiguring:
            case TurntablePhase::kStarting:
            case TurntablePhase::kRunning:
                fault(TurntableFault::kNodeReset, t, "node %u rebooted (boot-up during %s)", config_.node_id,
                      to_string(st_.phase));
                communication_failed();
                return;
            default: return;
        }
    }
    if (st_.phase == TurntablePhase::kRunning && hb->state != co::NmtState::kOperational) {
        fault(TurntableFault::kNmtState, t, "node %u left NMT operational (now %s)", config_.node_id,
              co::to_string(hb->state));
        communication_failed();
    }
}

void TurntableMaster::on_emcy(const CanFrame& frame, MonotonicUs t) {
    const auto e = co::decode_emcy(frame);
    if (!e) return;
    ++st_.emcy_received;
    EmcyRecord& r = emcy_[emcy_next_];
    r.timestamp_us = t;
    r.code = e->code;
    r.error_register = e->error_register;
    r.manufacturer = e->manufacturer;
    emcy_next_ = (emcy_next_ + 1) % emcy_.size();
    if (emcy_count_ < emcy_.size()) ++emcy_count_;
    if (e->code == co::emcy_code::kErrorReset) return;  // the drive's errors cleared: informational
    st_.emcy_code = e->code;
    st_.emcy_error_register = e->error_register;
    fault(TurntableFault::kEmergency, t, "EMCY 0x%04X (error register 0x%02X) from node %u", e->code,
          e->error_register, config_.node_id);
}

void TurntableMaster::on_tpdo1(const CanFrame& frame, MonotonicUs t) {
    const auto pdo = co::decode_tpdo1(frame, config_.node_id);
    if (!pdo) {
        if (st_.phase == TurntablePhase::kRunning || st_.phase == TurntablePhase::kStarting) {
            fault(TurntableFault::kPdoError, t,
                  "TPDO1 from node %u: %s (does the drive run another PDO mapping?)", config_.node_id,
                  pdo.error().message().c_str());
            communication_failed();
        }
        return;
    }
    ++st_.tpdos_received;
    last_tpdo_us_ = t;
    st_.statusword = pdo->statusword;
    const auto ps = ds::decode_power_state(pdo->statusword);
    st_.power_state = ps ? std::optional<ds::PowerState>(*ps) : std::nullopt;
    st_.enabled = ps && *ps == ds::PowerState::kOperationEnabled;
    st_.target_reached = (pdo->statusword & ds::sw::kTargetReached) != 0;
    st_.position_counts = pdo->position_actual_counts;

    // When did the drive sample this? At the newest SYNC before it arrived.
    MonotonicUs sample_us = 0;
    if (config_.sample_timestamp == SampleTimestamp::kSync) {
        for (std::size_t i = 0; i < sync_known_; ++i) {
            const MonotonicUs s = sync_times_[(sync_index_ + sync_times_.size() - i) % sync_times_.size()];
            if (s <= t) {
                sample_us = s;
                break;
            }
        }
        if (sample_us == 0 || t - sample_us > config_.max_tpdo_latency_us) {
            ++st_.late_samples;  // cannot tell which SYNC it answers: keep it out of the history
            sample_us = 0;
        }
    } else {
        sample_us = t > config_.receive_latency_us ? t - config_.receive_latency_us : 0;
    }
    if (sample_us != 0) history_.push(sample_us, pdo->position_actual_counts);
    if (!history_.empty()) {
        st_.position_unwrapped_counts = history_.newest_counts();
        st_.sample_us = history_.newest_us();
    } else {
        st_.position_unwrapped_counts = pdo->position_actual_counts;
    }
    st_.position_deg = history_.counts_to_deg(st_.position_unwrapped_counts);
    st_.position_wrapped_deg = AngleHistory::wrap_deg(st_.position_deg);

    if (st_.phase == TurntablePhase::kStarting) st_.phase = TurntablePhase::kRunning;
    if (st_.phase == TurntablePhase::kRunning) run_cycle(t);
}

void TurntableMaster::on_tpdo2(const CanFrame& frame, MonotonicUs t) {
    const auto pdo = co::decode_tpdo2(frame, config_.node_id);
    if (!pdo) {
        if (st_.phase == TurntablePhase::kRunning) {
            fault(TurntableFault::kPdoError, t,
                  "TPDO2 from node %u: %s (does the drive run another PDO mapping?)", config_.node_id,
                  pdo.error().message().c_str());
            communication_failed();
        }
        return;
    }
    st_.velocity_counts_per_s = pdo->velocity_actual_counts_per_s;
    st_.velocity_deg_per_s = static_cast<double>(pdo->velocity_actual_counts_per_s) * 360.0 /
                             static_cast<double>(config_.counts_per_turn);
    st_.mode_display = pdo->mode_display;
}

// ------------------------------------------------------------------- timers ---

void TurntableMaster::tick(MonotonicUs now) {
    if (heartbeat_producing_ && now >= next_heartbeat_us_) {
        if (auto f = co::encode_heartbeat({config_.master_node_id, co::NmtState::kOperational})) emit(*f);
        next_heartbeat_us_ += ms(config_.master_heartbeat_ms);
        if (next_heartbeat_us_ <= now) next_heartbeat_us_ = now + ms(config_.master_heartbeat_ms);
    }
    if (sync_running_ && now >= next_sync_us_) {
        if (auto f = co::encode_sync({})) emit(*f);
        sync_index_ = (sync_index_ + 1) % sync_times_.size();
        sync_times_[sync_index_] = now;
        if (sync_known_ < sync_times_.size()) ++sync_known_;
        ++st_.syncs_sent;
        next_sync_us_ += config_.sync_period_us;
        if (next_sync_us_ <= now) next_sync_us_ = now + config_.sync_period_us;  // late: skip, do not burst
    }
    if (active_job_ && now >= sdo_deadline_us_) {
        const co::SdoStep step = sdo_.on_timeout();
        if (step.frame) emit(*step.frame);
        const SdoJob job = *active_job_;
        active_job_.reset();
        on_job_failed(job, co::SdoAbortCode::kTimeout, true, now);
    }
    if (st_.phase == TurntablePhase::kResetting && now >= phase_deadline_us_)
        begin_probe(now);  // no boot-up seen
    if (st_.phase == TurntablePhase::kStarting && now >= phase_deadline_us_) {
        fault(TurntableFault::kNoResponse, now, "node %u sends no TPDO within %u ms of NMT start",
              config_.node_id, config_.boot_timeout_ms);
        communication_failed();
    }
    if (consumer_armed_ && now > consumer_deadline_us_) {
        fault(TurntableFault::kHeartbeatLost, now,
              "no heartbeat from node %u for more than %u ms (heartbeat_timeout_ms)", config_.node_id,
              config_.heartbeat_timeout_ms);
        communication_failed();
    }
    if (st_.phase == TurntablePhase::kRunning && now > last_tpdo_us_ + config_.pdo_timeout_us) {
        fault(TurntableFault::kPdoTimeout, now, "no TPDO from node %u for more than %u us", config_.node_id,
              config_.pdo_timeout_us);
        communication_failed();
    }
    pump_sdo(now);
}

// -------------------------------------------------------------------- cycle ---

bool TurntableMaster::standstill() const noexcept {
    return std::fabs(st_.velocity_deg_per_s) < config_.standstill_deg_per_s;
}

void TurntableMaster::send_rpdo(bool rpdo2, std::uint16_t controlword, std::int32_t value) {
    const auto frame = rpdo2 ? co::encode_rpdo2(config_.node_id, {controlword, value})
                             : co::encode_rpdo1(config_.node_id, {controlword, value});
    if (frame) emit(*frame);
    last_cw_ = controlword;
    st_.controlword = controlword;
}

void TurntableMaster::run_cycle(MonotonicUs now) {
    const auto& ps = st_.power_state;
    const bool drive_fault =
        ps && (*ps == ds::PowerState::kFault || *ps == ds::PowerState::kFaultReactionActive);
    const bool resetting =
        (target_ == PowerTarget::kEnabled && !enabled_reached_) || target_ == PowerTarget::kFaultReset;
    if (drive_fault && !resetting) {
        fault(TurntableFault::kDriveFault, now,
              "drive node %u is in %s (statusword 0x%04X, last EMCY 0x%04X)", config_.node_id,
              ds::to_string(*ps), st_.statusword, st_.emcy_code);
    } else if (target_ == PowerTarget::kEnabled && enabled_reached_ && ps &&
               *ps != ds::PowerState::kOperationEnabled) {
        fault(TurntableFault::kDriveFault, now, "drive node %u left operation enabled by itself (now %s)",
              config_.node_id, ds::to_string(*ps));
    }
    if (target_ == PowerTarget::kNone) return;  // passive until a command

    const std::uint16_t state = power_bits(now);
    bool rpdo2 = false;
    std::int32_t value = 0;
    const std::uint16_t mode = motion_bits(now, rpdo2, value);
    send_rpdo(rpdo2,
              static_cast<std::uint16_t>((state & ds::cw::kStateMachineBits) | (mode & ds::cw::kModeBits)),
              value);
}

std::uint16_t TurntableMaster::fault_reset_bits(MonotonicUs now) {
    // Bit 7 low for at least one cycle, then a rising edge held until the
    // drive leaves fault (or hold_us passes), then low again for the next try.
    const MonotonicUs hold_us = std::max<MonotonicUs>(100'000, 3ULL * config_.sync_period_us);
    if (last_cw_ & ds::cw::kFaultReset) return now - reset_edge_us_ >= hold_us ? 0x0000 : ds::cw::kFaultReset;
    if (reset_edges_ >= config_.fault_reset_attempts) {
        fault(TurntableFault::kFaultPersists, now,
              "drive node %u stays in fault after %u reset edges (statusword 0x%04X, last EMCY 0x%04X)",
              config_.node_id, reset_edges_, st_.statusword, st_.emcy_code);
        return 0x0000;
    }
    ++reset_edges_;
    reset_edge_us_ = now;
    return ds::cw::kFaultReset;
}

std::uint16_t TurntableMaster::power_bits(MonotonicUs now) {
    const auto& ps = st_.power_state;
    if (!ps) return last_cw_ & ds::cw::kStateMachineBits;
    const bool timed_out = now - target_since_us_ > ms(config_.state_timeout_ms);
    switch (target_) {
        case PowerTarget::kNone: return 0;
        case PowerTarget::kEnabled: {
            if (*ps == ds::PowerState::kFault) return fault_reset_bits(now);
            if (*ps == ds::PowerState::kOperationEnabled && !enabled_reached_) {
                enabled_reached_ = true;
                if (st_.activity == TurntableActivity::kEnabling) st_.activity = TurntableActivity::kIdle;
            }
            if (!enabled_reached_ && timed_out) {
                fault(TurntableFault::kStateTimeout, now,
                      "drive node %u did not reach operation enabled within %u ms (stuck in %s)",
                      config_.node_id, config_.state_timeout_ms, ds::to_string(*ps));
                return ds::command_bits(ds::DriveCommand::kQuickStop);
            }
            return ds::next_controlword_toward_enabled(*ps, last_cw_);
        }
        case PowerTarget::kReady:
            if (*ps == ds::PowerState::kReadyToSwitchOn) {
                if (st_.activity == TurntableActivity::kDisabling) st_.activity = TurntableActivity::kIdle;
            } else if (st_.activity == TurntableActivity::kDisabling && timed_out) {
                fault(TurntableFault::kStateTimeout, now,
                      "drive node %u did not shut down within %u ms (in %s)", config_.node_id,
                      config_.state_timeout_ms, ds::to_string(*ps));
            }
            return ds::command_bits(ds::DriveCommand::kShutdown);
        case PowerTarget::kDisabled: return ds::command_bits(ds::DriveCommand::kDisableVoltage);
        case PowerTarget::kQuickStop:
            if (st_.activity == TurntableActivity::kQuickStopping) {
                if ((*ps == ds::PowerState::kQuickStopActive || *ps == ds::PowerState::kSwitchOnDisabled) &&
                    standstill()) {
                    st_.activity = TurntableActivity::kIdle;
                } else if (timed_out) {
                    fault(TurntableFault::kStateTimeout, now,
                          "drive node %u did not quick-stop within %u ms (in %s)", config_.node_id,
                          config_.state_timeout_ms, ds::to_string(*ps));
                }
            }
            return ds::command_bits(ds::DriveCommand::kQuickStop);
        case PowerTarget::kFaultReset:
            if (*ps == ds::PowerState::kFault) {
                if (timed_out) {
                    fault(TurntableFault::kStateTimeout, now,
                          "drive node %u did not leave fault within %u ms", config_.node_id,
                          config_.state_timeout_ms);
                    return 0;
                }
                return fault_reset_bits(now);
            }
            if (*ps == ds::PowerState::kFaultReactionActive) return 0;  // leaves for fault by itself
            target_ = PowerTarget::kDisabled;
            if (st_.activity == TurntableActivity::kFaultResetting) st_.activity = TurntableActivity::kIdle;
            return ds::command_bits(ds::DriveCommand::kDisableVoltage);
    }
    return 0;
}

void TurntableMaster::check_mode(MonotonicUs now) {
    if (!want_mode_ || mode_ready_) return;
    if (is_mode(st_.mode_display, *want_mode_)) {
        mode_ready_ = true;
        return;
    }
    if (mode_write_acked_ && now - mode_since_us_ > ms(config_.mode_timeout_ms)) {
        fault(TurntableFault::kModeTimeout, now,
              "drive node %u shows mode %d in 0x6061, not %s, %u ms after the 0x6060 write", config_.node_id,
              st_.mode_display, ds::to_string(*want_mode_), config_.mode_timeout_ms);
    }
}

std::uint16_t TurntableMaster::motion_bits(MonotonicUs now, bool& rpdo2, std::int32_t& value) {
    rpdo2 = is_mode(st_.mode_display, ds::OperationMode::kProfilePosition) ||
            is_mode(st_.mode_display, ds::OperationMode::kHoming);
    value = rpdo2 ? hold_target_counts_ : 0;
    const bool operational = target_ == PowerTarget::kEnabled && st_.power_state &&
                             *st_.power_state == ds::PowerState::kOperationEnabled;
    if (!operational) {
        pp_phase_ = ds::PpPhase::kIdle;
        return ds::cw::kHalt;
    }
    const std::int32_t position = st_.position_counts;
    switch (motion_) {
        case Motion::kNone: return ds::cw::kHalt;

        case Motion::kVelocity:
            rpdo2 = false;
            value = 0;
            check_mode(now);
            if (!mode_ready_ || motion_ != Motion::kVelocity) return ds::cw::kHalt;
            if (halting_) {
                if (standstill()) {
                    motion_ = Motion::kNone;
                    halting_ = false;
                    st_.activity = TurntableActivity::kIdle;
                }
                return 0;  // target velocity 0: the drive ramps down with 0x6084
            }
            value = spin_counts_per_s_;
            st_.activity = TurntableActivity::kSpinning;
            return 0;

        case Motion::kPosition: {
            rpdo2 = true;
            value = hold_target_counts_;
            check_mode(now);
            if (!mode_ready_ || motion_ != Motion::kPosition) return ds::cw::kHalt;
            if (halting_) {
                if (standstill()) {
                    motion_ = Motion::kNone;
                    halting_ = false;
                    hold_target_counts_ = position;
                    st_.activity = TurntableActivity::kIdle;
                }
                return ds::cw::kHalt;
            }
            value = move_target_counts_;
            const ds::PpSetPointStep step = ds::pp_set_point_step(
                pp_phase_, st_.statusword, !set_point_taken_, config_.pp_change_immediately, false);
            if (pp_phase_ == ds::PpPhase::kIdle && step.phase == ds::PpPhase::kAwaitAck) {
                set_point_taken_ = true;
                set_point_since_us_ = now;
            } else if (!set_point_taken_ && now - motion_since_us_ > ms(config_.set_point_timeout_ms) +
                                                                         ms(config_.mode_timeout_ms)) {
                fault(TurntableFault::kSetPointTimeout, now,
                      "drive node %u keeps set-point acknowledge (statusword bit 12) set: cannot send a "
                      "set-point",
                      config_.node_id);
                return ds::cw::kHalt;
            }
            if (pp_phase_ == ds::PpPhase::kAwaitAck && step.phase == ds::PpPhase::kAwaitAck &&
                now - set_point_since_us_ > ms(config_.set_point_timeout_ms)) {
                fault(TurntableFault::kSetPointTimeout, now,
                      "drive node %u did not acknowledge the set-point (statusword bit 12) within %u ms",
                      config_.node_id, config_.set_point_timeout_ms);
                return ds::cw::kHalt;
            }
            pp_phase_ = step.phase;
            st_.activity = TurntableActivity::kMoving;
            const double window_counts =
                config_.in_position_window_deg * static_cast<double>(config_.counts_per_turn) / 360.0;
            const double error_counts =
                std::fabs(static_cast<double>(position) - static_cast<double>(move_target_counts_));
            if (set_point_taken_ && pp_phase_ == ds::PpPhase::kIdle &&
                (st_.statusword & ds::sw::kTargetReached) != 0 && error_counts <= window_counts) {
                motion_ = Motion::kNone;
                hold_target_counts_ = move_target_counts_;
                st_.activity = TurntableActivity::kIdle;
                return step.mode_bits;
            }
            if (now - motion_since_us_ > ms(config_.move_timeout_ms)) {
                fault(TurntableFault::kMoveTimeout, now, "drive node %u did not reach %d counts within %u ms",
                      config_.node_id, move_target_counts_, config_.move_timeout_ms);
                return ds::cw::kHalt;
            }
            return step.mode_bits;
        }

        case Motion::kHoming: {
            rpdo2 = true;
            value = hold_target_counts_;
            check_mode(now);
            if (homing_params_pending_ || !mode_ready_ || motion_ != Motion::kHoming) return ds::cw::kHalt;
            if (halting_) {
                if (standstill()) {
                    motion_ = Motion::kNone;
                    halting_ = false;
                    st_.activity = TurntableActivity::kIdle;
                }
                return ds::cw::kHalt;
            }
            st_.activity = TurntableActivity::kHoming;
            if (homing_cycles_ == -1) {  // one cycle with bit 4 low and halt clear
                homing_cycles_ = -2;
                return 0;
            }
            if (homing_cycles_ == -2) {  // the rising edge starts homing
                homing_cycles_ = 0;
                history_.clear();  // the drive's zero moves
                return ds::cw::kHomingStart;
            }
            ++homing_cycles_;
            if (homing_cycles_ >= kHomingTrustCycles) {
                const auto hs = ds::decode_homing_status(st_.statusword);
                if (hs && *hs == ds::HomingStatus::kCompleted) {
                    st_.homed = true;
                    history_.clear();
                    hold_target_counts_ = position;
                    motion_ = Motion::kNone;
                    st_.activity = TurntableActivity::kIdle;
                    return 0;
                }
                if (!hs || *hs == ds::HomingStatus::kErrorMoving || *hs == ds::HomingStatus::kErrorStopped) {
                    fault(TurntableFault::kHomingError, now,
                          "drive node %u reports a homing error (statusword 0x%04X, method %d)",
                          config_.node_id, st_.statusword, config_.homing_method);
                    return 0;
                }
                if (*hs == ds::HomingStatus::kInterrupted && homing_cycles_ > kHomingInterruptedCycles) {
                    fault(TurntableFault::kHomingError, now,
                          "drive node %u did not start homing (statusword 0x%04X: interrupted, method %d)",
                          config_.node_id, st_.statusword, config_.homing_method);
                    return 0;
                }
            }
            if (now - motion_since_us_ > ms(config_.homing_timeout_ms)) {
                fault(TurntableFault::kHomingTimeout, now,
                      "drive node %u did not complete homing within %u ms", config_.node_id,
                      config_.homing_timeout_ms);
                return 0;
            }
            return ds::cw::kHomingStart;
        }
    }
    return ds::cw::kHalt;
}

}  // namespace emask::drivers
