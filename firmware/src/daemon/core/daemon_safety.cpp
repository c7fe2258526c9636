// The safety supervisor (docs/firmware.md "Safety"): e-stop, light health,
// faults and the safe state.
//
// Order of a reaction matters. The fast actions come first and are local to
// this thread: the GPIO light-enable line (power to the lights) drops and
// the quick-stop frame goes onto the CAN bus before anything else is done.
// The slow ones follow: the Modbus all-off (a second, independent cut, on the
// light thread) and ending the session (on the storage thread).
#include <algorithm>

#include "daemon/common/log.hpp"
#include "daemon/core/daemon.hpp"

namespace emask::firmware::daemon {

namespace hid = protocol::hid;
using drivers::GpioRole;
using drivers::monotonic_now_us;
using drivers::MonotonicUs;

void Daemon::lights_gpio(bool on) {
    if (!on) lines_->strobe_stop();
    if (drivers::Status s = lines_->set(GpioRole::kLightEnable, on); !s) {
        log_error("gpio", {{"line", "light_enable"}, {"error", s.message()}});
        on = false;  // refused (e-stop pressed) or failed: the light is not on
    }
    if (!on && lines_->has(GpioRole::kProjectorEnable)) (void)lines_->set(GpioRole::kProjectorEnable, false);
    lights_on_ = on;
}

void Daemon::service_safety_events() {
    SafetyEvent event;
    while (lines_->pop_event(event)) {
        const drivers::GpioEvent& e = event.gpio;
        if (e.role == GpioRole::kEstop) {
            on_estop(event);
        } else if (e.role == GpioRole::kStartButton && e.edge == drivers::GpioEdge::kRising) {
            // The kiosk's start button: a scan with the board's defaults.
            if (state_.state() == hid::DaemonState::kIdle) {
                log_notice("start_button", {});
                hid::StartScan args;
                args.columns = static_cast<std::uint16_t>(config_.calibration.panorama_columns);
                args.spin_speed_mdeg_per_s =
                    static_cast<std::uint32_t>(config_.calibration.scan_speed_deg_per_s * 1000.0);
                begin_scan(args, "start button");
            } else {
                log_info("start_button", {{"ignored", hid::to_string(state_.state())}});
            }
        }
    }
}

void Daemon::on_estop(const SafetyEvent& event) {
    const MonotonicUs now = monotonic_now_us();
    if (event.gpio.edge != drivers::GpioEdge::kRising) {
        estop_pressed_ = false;
        state_.cause_gone(hid::fault::kEstop, now);
        log_notice("estop", {{"pressed", false}});
        return;
    }
    if (estop_pressed_) return;
    estop_pressed_ = true;
    // The safety thread has already cut the light power lines and sent the
    // quick stop (SafetyLines::react); here the slower part follows.
    lights_on_ = false;
    last_estop_reaction_us_ = event.reaction_us;
    log_notice("estop", {{"pressed", true},
                         {"reaction_us", static_cast<long long>(event.reaction_us)},
                         {"target_ms", config_.limits.estop_reaction_ms},
                         {"seen_by_loop_us", static_cast<long long>(now - event.gpio.timestamp_us)}});
    (void)light_->all_off();
    state_.raise(hid::fault::kEstop, "e-stop pressed", now);
    abort_activity("e-stop pressed");
}

void Daemon::fault(std::uint32_t bits, const std::string& reason) {
    const MonotonicUs now = monotonic_now_us();
    const bool new_cause = (state_.active_causes() & bits) != bits;
    state_.raise(bits, reason, now);
    if (new_cause) log_error("fault", {{"bits", state_.describe_faults()}, {"reason", reason}});
    if (is_fatal_fault(bits)) {
        abort_activity(reason);
        make_safe(reason.c_str());
    }
}

void Daemon::make_safe(const char* why) {
    lights_gpio(false);
    (void)light_->all_off();
    const drivers::TurntableStatus table = table_->status();
    if (table.enabled && std::abs(table.velocity_deg_per_s) > table_->config().standstill_deg_per_s) {
        (void)table_->stop();
    }
    log_info("safe_state", {{"why", why}});
}

void Daemon::abort_activity(const std::string& reason) {
    if (scan_phase_ != ScanPhase::kNone && scan_phase_ != ScanPhase::kWriting) {
        finish_scan(false, reason);
    } else if (track_phase_ != TrackPhase::kNone) {
        finish_tracking(false, reason);
    }
    if (state_.state() == hid::DaemonState::kHoming) {
        (void)table_->stop();
        state_.end_activity(reason, monotonic_now_us());
    }
}

void Daemon::service_light_events() {
    LightEvent event;
    while (light_->pop_event(event)) {
        const MonotonicUs now = monotonic_now_us();
        if (event.kind == LightEvent::Kind::kHealthChanged) {
            light_health_ = event.health;
            light_reported_ = true;
            constexpr std::uint32_t kLightBits =
                hid::fault::kLightFault | hid::fault::kLightOvertemp | hid::fault::kLightTimeout;
            const std::uint32_t bits = event.health.fault_bits() & kLightBits;
            log_info("light_health", {{"healthy", event.health.healthy()},
                                      {"reason", event.health.reason},
                                      {"max_temperature_c", event.health.max_temperature_c}});
            if (bits != 0) fault(bits, "light controller: " + event.health.reason);
            if ((kLightBits & ~bits) != 0) state_.cause_gone(kLightBits & ~bits, now);
            continue;
        }
        // kRequestDone
        if (event.ticket == light_ticket_) {
            light_ticket_done_ = true;
            light_ticket_error_ = event.code == drivers::StatusCode::kOk ? "" : event.message;
        }
        if (pending_light_ && pending_light_->ticket == event.ticket) {
            hid::ResultCode code = hid::ResultCode::kOk;
            if (event.code != drivers::StatusCode::kOk) {
                log_warning("set_light", {{"error", event.message}});
                code = event.code == drivers::StatusCode::kBadState ? hid::ResultCode::kFaultActive
                                                                    : hid::ResultCode::kInternalError;
            } else if (pending_light_->limited) {
                code = hid::ResultCode::kLimited;
            }
            reply(pending_light_->request_id, hid::Opcode::kSetLight, code);
            pending_light_.reset();
        }
    }
}

}  // namespace emask::firmware::daemon
