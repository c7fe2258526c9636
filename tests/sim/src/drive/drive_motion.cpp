// The virtual drive's CiA 402 side: the power state machine, the profile
// generators of profile velocity / profile position / homing, the position
// loop, status bits, following error and the fault reaction, stepping the
// table physics. Equations: docs/sim/drive.md "Physics" and "CiA 402".
#include <algorithm>
#include <cmath>
#include <numbers>

#include "drive_core.hpp"
#include "emask/protocol/canopen/emcy.hpp"

namespace emask::sim {

namespace {

constexpr double kMaxSubstepS = 200e-6;  // physics substep: explicit Euler, τ >= 1 ms
constexpr std::uint16_t kFollowingErrorEmcy = 0x8611;

constexpr std::int8_t kPp = static_cast<std::int8_t>(ds::OperationMode::kProfilePosition);
constexpr std::int8_t kPv = static_cast<std::int8_t>(ds::OperationMode::kProfileVelocity);
constexpr std::int8_t kHm = static_cast<std::int8_t>(ds::OperationMode::kHoming);

std::uint8_t error_class_bits(std::uint16_t code) {
    std::uint8_t r = co::error_register::kGeneric;
    switch (code >> 12) {
        case 0x2: r |= co::error_register::kCurrent; break;
        case 0x3: r |= co::error_register::kVoltage; break;
        case 0x4: r |= co::error_register::kTemperature; break;
        case 0x8:
            if ((code & 0x0F00) <= 0x0200)
                r |= co::error_register::kCommunication;  // 81xx, 82xx
            else
                r |= co::error_register::kDeviceProfile;  // 86xx control (following error ...)
            break;
        default: break;
    }
    return r;
}

}  // namespace

double DriveCore::ramp(double v, double target, double accel, double decel, double dt) const noexcept {
    if (v == target) return v;
    const bool slowing = target * v < 0 || std::fabs(target) < std::fabs(v);
    const double step = (slowing ? decel : accel) * dt;
    if (std::fabs(target - v) <= step) return target;
    return v + std::copysign(step, target - v);
}

bool DriveCore::switch_at(double c) const noexcept {
    const double start = std::fmod(counts_from_deg(opt_.home_switch_start_deg), cpt_);
    const double width = counts_from_deg(opt_.home_switch_width_deg);
    double d = std::fmod(c - start, cpt_);
    if (d < 0) d += cpt_;
    return d < width;
}

std::int32_t DriveCore::position_actual_counts() const noexcept {
    // The encoder quantises; i32 wraps like the drive's register does.
    const auto c = static_cast<std::int64_t>(std::floor(physics_.position_counts() - encoder_offset_));
    return static_cast<std::int32_t>(static_cast<std::uint32_t>(static_cast<std::uint64_t>(c)));
}

double DriveCore::angle_deg() const noexcept { return physics_.position_counts() * 360.0 / cpt_; }
double DriveCore::velocity_deg_per_s() const noexcept {
    return physics_.velocity_counts_per_s() * 360.0 / cpt_;
}

// ------------------------------------------------------------ statusword ---

std::uint16_t DriveCore::statusword() const noexcept {
    std::uint16_t sw = 0;
    switch (power_) {
        case ds::PowerState::kNotReadyToSwitchOn: sw = 0x0000; break;
        case ds::PowerState::kSwitchOnDisabled: sw = 0x0040; break;
        case ds::PowerState::kReadyToSwitchOn: sw = 0x0031; break;  // + voltage enabled (bit 4)
        case ds::PowerState::kSwitchedOn: sw = 0x0033; break;
        case ds::PowerState::kOperationEnabled: sw = 0x0037; break;
        case ds::PowerState::kQuickStopActive: sw = 0x0017; break;
        case ds::PowerState::kFaultReactionActive: sw = 0x001F; break;
        case ds::PowerState::kFault: sw = 0x0008; break;
    }
    if (on_bus_) sw |= ds::sw::kRemote;  // controlled over CAN
    if (power_ == ds::PowerState::kOperationEnabled) sw |= mode_bits();
    return sw;
}

std::uint16_t DriveCore::mode_bits() const noexcept {
    const bool halt = (controlword_ & ds::cw::kHalt) != 0;
    const double v = physics_.velocity_counts_per_s();
    const bool stopped = v_ref_ == 0 && std::fabs(v) <= velocity_threshold_;
    std::uint16_t bits = 0;
    switch (mode_display_) {
        case kPv:
            if (halt ? stopped : velocity_ok_s_ * 1000.0 >= velocity_window_ms_)
                bits |= ds::sw::kTargetReached;
            if (speed_zero_s_ * 1000.0 >= velocity_threshold_ms_) bits |= ds::sw::kSpeedZero;
            if (following_error_) bits |= ds::sw::kMaxSlippage;
            if (std::fabs(static_cast<double>(target_velocity_)) >
                physics_.params().max_velocity_counts_per_s)
                bits |= ds::sw::kInternalLimit;
            break;
        case kPp:
            if (halt ? stopped : (!pp_active_ && in_window_s_ * 1000.0 >= position_window_ms_))
                bits |= ds::sw::kTargetReached;
            if (set_point_ack_) bits |= ds::sw::kSetPointAcknowledge;
            if (following_error_) bits |= ds::sw::kFollowingError;
            break;
        case kHm:
            switch (homing_) {
                case HomingPhase::kInterrupted: bits |= ds::sw::kTargetReached; break;
                case HomingPhase::kSearching: break;
                case HomingPhase::kStopping: bits |= ds::sw::kHomingAttained; break;
                case HomingPhase::kAttained: bits |= ds::sw::kHomingAttained | ds::sw::kTargetReached; break;
                case HomingPhase::kError:
                    bits |= ds::sw::kHomingError;
                    if (stopped) bits |= ds::sw::kTargetReached;
                    break;
            }
            if (following_error_) bits |= ds::sw::kHomingError;
            break;
        default: break;
    }
    return bits;
}

// ------------------------------------------------- power state machine ---

void DriveCore::enter_operation_enabled() {
    power_ = ds::PowerState::kOperationEnabled;
    p_ref_ = physics_.position_counts();
    v_ref_ = 0;
    p_target_ = p_ref_;
    pp_active_ = false;
    pp_buffered_ = false;
    set_point_ack_ = false;
    if (homing_ != HomingPhase::kAttained) homing_ = HomingPhase::kInterrupted;
    error_beyond_s_ = 0;
    following_error_ = false;
    following_error_s_ = 0;
}

void DriveCore::process_controlword(std::uint16_t previous) {
    cw_dirty_ = false;
    const std::uint16_t cw = controlword_;
    using P = ds::PowerState;
    using C = ds::DriveCommand;
    if (power_ == P::kFault) {
        if (ds::is_fault_reset_edge(previous, cw)) {  // transition 15
            power_ = P::kSwitchOnDisabled;
            error_register_ = 0;
            following_error_ = false;
            following_error_s_ = 0;
            error_beyond_s_ = 0;
            send_emcy(co::emcy_code::kErrorReset, 0);
        }
        return;
    }
    if (power_ == P::kFaultReactionActive || power_ == P::kNotReadyToSwitchOn) return;
    const C cmd = ds::decode_command(cw);
    switch (power_) {
        case P::kSwitchOnDisabled:
            if (cmd == C::kShutdown) power_ = P::kReadyToSwitchOn;  // 2
            break;
        case P::kReadyToSwitchOn:
            if (cmd == C::kSwitchOn || cmd == C::kEnableOperation)
                power_ = P::kSwitchedOn;  // 3
            else if (cmd == C::kDisableVoltage || cmd == C::kQuickStop)
                power_ = P::kSwitchOnDisabled;  // 7
            break;
        case P::kSwitchedOn:
            if (cmd == C::kEnableOperation)
                enter_operation_enabled();  // 4
            else if (cmd == C::kShutdown)
                power_ = P::kReadyToSwitchOn;  // 6
            else if (cmd == C::kDisableVoltage || cmd == C::kQuickStop)
                power_ = P::kSwitchOnDisabled;  // 10
            break;
        case P::kOperationEnabled:
            if (cmd == C::kSwitchOn || cmd == C::kDisableOperation)
                power_ = P::kSwitchedOn;  // 5
            else if (cmd == C::kShutdown)
                power_ = P::kReadyToSwitchOn;  // 8
            else if (cmd == C::kDisableVoltage)
                power_ = P::kSwitchOnDisabled;  // 9
            else if (cmd == C::kQuickStop)      // 11 (option 0: no ramp, the motor lets go at once)
                power_ = quick_stop_option_ == 0 ? P::kSwitchOnDisabled : P::kQuickStopActive;
            break;
        case P::kQuickStopActive:
            if (cmd == C::kDisableVoltage)
                power_ = P::kSwitchOnDisabled;  // 12
            else if (cmd == C::kEnableOperation && (quick_stop_option_ == 5 || quick_stop_option_ == 6))
                power_ = P::kOperationEnabled;  // 16: resume from where the ramp got to
            break;
        default: break;
    }
    if (power_ != P::kOperationEnabled) return;

    const bool bit4 = (cw & ds::cw::kModeBit4) != 0;
    const bool bit4_rose = bit4 && (previous & ds::cw::kModeBit4) == 0;
    if (mode_display_ == kPp) {
        if (bit4_rose) {
            const double base = pp_active_ ? p_target_ : p_ref_;
            const double requested = static_cast<double>(target_position_) + encoder_offset_;
            const double target =
                (cw & ds::cw::kRelative) != 0 ? base + static_cast<double>(target_position_) : requested;
            if (!pp_active_ || (cw & ds::cw::kChangeSetImmediately) != 0) {
                p_target_ = target;
                pp_active_ = true;
                pp_buffered_ = false;
                in_window_s_ = 0;
            } else {
                pp_buffer_ = target;  // single set-point buffer: taken when this move ends
                pp_buffered_ = true;
            }
            set_point_ack_ = true;
        } else if (!bit4) {
            set_point_ack_ = pp_buffered_;  // the buffer is free again unless still full
        }
    } else if (mode_display_ == kHm) {
        if (bit4_rose)
            start_homing();
        else if (!bit4 && homing_ == HomingPhase::kSearching)
            homing_ = HomingPhase::kInterrupted;
    }
}

void DriveCore::raise_fault(std::uint16_t code) {
    error_code_ = code;
    error_register_ |= error_class_bits(code);
    std::rotate(error_history_.rbegin(), error_history_.rbegin() + 1, error_history_.rend());
    error_history_[0] = code;
    if (error_history_count_ < error_history_.size()) ++error_history_count_;
    send_emcy(code, error_register_);
    using P = ds::PowerState;
    if (power_ == P::kFault || power_ == P::kFaultReactionActive) return;
    // With the motor powered the fault reaction ramps down first (13 -> 14);
    // otherwise there is nothing to react with.
    power_ = (power_ == P::kOperationEnabled || power_ == P::kQuickStopActive) ? P::kFaultReactionActive
                                                                               : P::kFault;
    pp_active_ = false;
    pp_buffered_ = false;
    set_point_ack_ = false;
    if (homing_ == HomingPhase::kSearching || homing_ == HomingPhase::kStopping)
        homing_ = HomingPhase::kInterrupted;
}

void DriveCore::apply_mode_change() {
    pending_mode_change_ = false;
    mode_display_ = mode_;
    p_ref_ = physics_.position_counts();
    p_target_ = p_ref_;
    pp_active_ = false;
    pp_buffered_ = false;
    set_point_ack_ = false;
    in_window_s_ = 0;
    velocity_ok_s_ = 0;
    error_beyond_s_ = 0;
    if (homing_ != HomingPhase::kAttained) homing_ = HomingPhase::kInterrupted;
}

// ----------------------------------------------------------------- homing ---

void DriveCore::start_homing() {
    const double pos = physics_.position_counts();
    homing_segment_ = 0;
    homing_travel_ = 0;
    switch_prev_ = switch_at(pos);
    if (homing_method_ == 35 || homing_method_ == 37) {  // the current position is home
        encoder_offset_ = pos - static_cast<double>(home_offset_);
        homing_ = HomingPhase::kStopping;
        return;
    }
    if (homing_method_ != 19 && homing_method_ != 20) {  // 0 or never written
        homing_ = HomingPhase::kError;
        return;
    }
    // Both methods home on the switch's negative edge. 19 ends moving
    // negative out of the switch (active -> inactive), 20 ends moving
    // positive into it (inactive -> active); the last segment is always slow.
    const bool active = switch_prev_;
    if (homing_method_ == 19) {
        if (active)
            homing_segments_ = {HomingSegment{-1, false, false}};
        else
            homing_segments_ = {HomingSegment{+1, true, true}, HomingSegment{-1, false, false}};
        homing_segment_count_ = active ? 1 : 2;
    } else {
        if (active)
            homing_segments_ = {HomingSegment{-1, true, false}, HomingSegment{+1, false, true}};
        else
            homing_segments_ = {HomingSegment{+1, true, true}, HomingSegment{-1, false, false},
                                HomingSegment{+1, false, true}};
        homing_segment_count_ = active ? 2 : 3;
    }
    homing_ = HomingPhase::kSearching;
}

void DriveCore::homing_step(double dt_s, double& v_target, double& accel) {
    accel = static_cast<double>(homing_accel_);
    v_target = 0;
    if (homing_ != HomingPhase::kSearching) return;
    const HomingSegment& seg = homing_segments_[homing_segment_];
    v_target = seg.direction * static_cast<double>(seg.fast ? homing_speed_fast_ : homing_speed_slow_);
    homing_travel_ += std::fabs(v_ref_) * dt_s;
    if (homing_travel_ > 2.0 * cpt_) homing_ = HomingPhase::kError;  // no switch within two turns
}

// ---------------------------------------------------------------- physics ---

void DriveCore::advance(drivers::MonotonicUs t_us) {
    if (t_us <= physics_us_) return;
    const double total_s = static_cast<double>(t_us - physics_us_) * 1e-6;
    // Long gaps (a paused process) still run in bounded work.
    const double n = std::min(std::ceil(total_s / kMaxSubstepS), 100'000.0);
    const double dt = total_s / n;
    for (int i = 0; i < static_cast<int>(n); ++i) physics_step(dt);
    physics_us_ = t_us;
    if (!truth_published_ || t_us - last_truth_us_ >= opt_.truth_period_us) {
        truth_published_ = true;
        last_truth_us_ = t_us;
        const double rad_per_count = 2 * std::numbers::pi / cpt_;
        world_.turntable.publish(TurntableSample{t_us, physics_.position_counts() * rad_per_count,
                                                 physics_.velocity_counts_per_s() * rad_per_count});
    }
}

void DriveCore::physics_step(double dt) {
    using P = ds::PowerState;
    if (pending_mode_change_) apply_mode_change();
    const bool stalled = world_.faults.drive_stall.load();
    const bool halt = (controlword_ & ds::cw::kHalt) != 0;
    const double pos = physics_.position_counts();
    const double kp =
        opt_.position_gain_per_s > 0 ? opt_.position_gain_per_s : 1.0 / (4.0 * opt_.velocity_time_constant_s);
    const double vmax = physics_.params().max_velocity_counts_per_s;
    const double accel = static_cast<double>(profile_accel_);
    const double decel = static_cast<double>(profile_decel_);
    const double qs_decel =
        (quick_stop_option_ == 1 || quick_stop_option_ == 5) ? decel : static_cast<double>(quick_stop_decel_);
    bool powered = true;
    bool position_loop = true;
    bool integrated = false;  // p_ref_ already set this step
    const double v_ref_before = v_ref_;
    switch (power_) {
        case P::kOperationEnabled:
            if (mode_display_ == kPv) {
                const double target =
                    halt ? 0.0 : std::clamp(static_cast<double>(target_velocity_), -vmax, vmax);
                v_ref_ = ramp(v_ref_, target, accel, decel, dt);
                position_loop = false;
            } else if (mode_display_ == kPp && pp_active_ && !halt) {
                const double e = p_target_ - p_ref_;
                const double v_des = std::copysign(
                    std::min(static_cast<double>(profile_velocity_), std::sqrt(2.0 * decel * std::fabs(e))),
                    e);
                v_ref_ = ramp(v_ref_, std::clamp(v_des, -vmax, vmax), accel, decel, dt);
                const double e_next = p_target_ - (p_ref_ + v_ref_ * dt);
                if (e_next * e <= 0 || std::fabs(e_next) < 0.5) {  // arrived (or would cross): exact stop
                    v_ref_ = 0;
                    pp_active_ = false;
                    p_ref_ = p_target_;
                    integrated = true;
                    if (pp_buffered_) {
                        p_target_ = pp_buffer_;
                        pp_buffered_ = false;
                        pp_active_ = true;
                        in_window_s_ = 0;
                        if ((controlword_ & ds::cw::kNewSetPoint) == 0) set_point_ack_ = false;
                    }
                }
            } else if (mode_display_ == kHm && !halt) {
                double v_target = 0;
                double a = 0;
                homing_step(dt, v_target, a);
                v_ref_ = ramp(v_ref_, v_target, a, a, dt);
            } else {
                if (mode_display_ == kHm && halt && homing_ == HomingPhase::kSearching)
                    homing_ = HomingPhase::kInterrupted;
                v_ref_ = ramp(v_ref_, 0, decel, decel, dt);  // halt / hold
            }
            break;
        case P::kQuickStopActive: v_ref_ = ramp(v_ref_, 0, qs_decel, qs_decel, dt); break;
        case P::kFaultReactionActive:
            v_ref_ = ramp(v_ref_, 0, qs_decel, qs_decel, dt);
            position_loop = false;  // the fault may be the position loop's: brake on velocity
            break;
        default:
            powered = false;
            v_ref_ = 0;
            break;
    }
    if (!integrated) p_ref_ += v_ref_ * dt;
    // Velocity and acceleration feed-forward (τ·a_ref cancels the loop's lag
    // on ramps), plus the position loop where it is closed.
    const double a_ref = (v_ref_ - v_ref_before) / dt;
    const double command =
        v_ref_ + opt_.velocity_time_constant_s * a_ref + (position_loop ? kp * (p_ref_ - pos) : 0.0);
    physics_.step(dt, command, powered, stalled);
    const double new_pos = physics_.position_counts();
    const double v = physics_.velocity_counts_per_s();
    if (!position_loop || !powered) p_ref_ = new_pos;

    // Homing: the switch input is sampled every step; the edge is latched
    // where the cam's edge is (a capture input), not where the step ended.
    if (power_ == P::kOperationEnabled && mode_display_ == kHm) {
        const bool sw = switch_at(new_pos);
        if (homing_ == HomingPhase::kSearching && sw != switch_prev_) {
            const HomingSegment& seg = homing_segments_[homing_segment_];
            const int moving = v > 0 ? 1 : (v < 0 ? -1 : 0);
            if (sw == seg.wanted_active && moving == seg.direction) {
                if (homing_segment_ + 1 == homing_segment_count_) {
                    const double start = counts_from_deg(opt_.home_switch_start_deg);
                    const double edge = start + std::round((new_pos - start) / cpt_) * cpt_;
                    encoder_offset_ = edge - static_cast<double>(home_offset_);
                    homing_ = HomingPhase::kStopping;
                } else {
                    ++homing_segment_;
                }
            }
        }
        switch_prev_ = sw;
        if (homing_ == HomingPhase::kStopping && v_ref_ == 0 && std::fabs(v) <= velocity_threshold_)
            homing_ = HomingPhase::kAttained;
    }

    // Ends of ramps that change the state by themselves.
    const bool at_rest = v_ref_ == 0 && (std::fabs(v) <= velocity_threshold_ || stalled);
    if (power_ == P::kFaultReactionActive && at_rest) power_ = P::kFault;  // 14
    if (power_ == P::kQuickStopActive && at_rest && (quick_stop_option_ == 1 || quick_stop_option_ == 2))
        power_ = P::kSwitchOnDisabled;  // 12 after the ramp

    // Status timers and the following error / slippage monitor.
    if (power_ != P::kOperationEnabled) {
        in_window_s_ = velocity_ok_s_ = speed_zero_s_ = error_beyond_s_ = 0;
        following_error_ = false;
        following_error_s_ = 0;
        return;
    }
    in_window_s_ =
        (!pp_active_ && std::fabs(p_target_ - new_pos) <= position_window_) ? in_window_s_ + dt : 0;
    const double v_target = halt ? 0.0 : static_cast<double>(target_velocity_);
    velocity_ok_s_ = std::fabs(v - v_target) <= velocity_window_ ? velocity_ok_s_ + dt : 0;
    speed_zero_s_ = std::fabs(v) <= velocity_threshold_ ? speed_zero_s_ + dt : 0;
    const bool beyond = mode_display_ == kPv
                            ? std::fabs(v_ref_ - v) > static_cast<double>(max_slippage_)
                            : std::fabs(p_ref_ - new_pos) > static_cast<double>(following_window_);
    error_beyond_s_ = beyond ? error_beyond_s_ + dt : 0;
    following_error_ = error_beyond_s_ * 1000.0 > following_timeout_ms_;
    following_error_s_ = following_error_ ? following_error_s_ + dt : 0;
    if (following_error_s_ * 1000.0 >= opt_.following_error_fault_ms) raise_fault(kFollowingErrorEmcy);
}

}  // namespace emask::sim
