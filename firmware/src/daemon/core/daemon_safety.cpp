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
    if (!on) {
        if (gpio_->has(GpioRole::kStrobe)) (void)gpio_->set(GpioRole::kStrobe, false);
        strobe_high_ = false;
    }
    if (drivers::Status s = gpio_->set(GpioRole::kLightEnable, on); !s) {
        log_error("gpio", {{"line", "light_enable"}, {"error", s.message()}});
    }
    if (!on && gpio_->has(GpioRole::kProjectorEnable)) (void)gpio_->set(GpioRole::kProjectorEnable, false);
    lights_on_ = on;
}

void Daemon::service_gpio() {
    std::array<drivers::GpioEvent, 16> events{};
    for (;;) {
        auto n = gpio_->poll_events(events);
        if (!n) {
            log_error("gpio", {{"error", n.status().message()}});
            return;
        }
        for (std::size_t i = 0; i < *n; ++i) {
            const drivers::GpioEvent& e = events[i];
            if (e.role == GpioRole::kEstop) {
                on_estop(e.edge == drivers::GpioEdge::kRising, e.timestamp_us);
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
        if (*n < events.size()) return;
    }
}

void Daemon::on_estop(bool pressed, MonotonicUs edge_us) {
    const MonotonicUs now = monotonic_now_us();
    if (!pressed) {
        estop_pressed_ = false;
        state_.cause_gone(hid::fault::kEstop, now);
        log_notice("estop", {{"pressed", false}});
        return;
    }
    if (estop_pressed_) return;
    estop_pressed_ = true;
    // 1. Power to the lights off and 2. quick stop on the bus, before anything else.
    lights_gpio(false);
    (void)table_->quick_stop();
    const MonotonicUs reacted = monotonic_now_us();
    last_estop_reaction_us_ = static_cast<std::int64_t>(reacted) - static_cast<std::int64_t>(edge_us);
    log_notice("estop", {{"pressed", true},
                         {"reaction_us", static_cast<long long>(last_estop_reaction_us_)},
                         {"target_ms", config_.limits.estop_reaction_ms}});
    // 3. The slow, independent cut and the bookkeeping.
    (void)light_->all_off();
    state_.raise(hid::fault::kEstop, "e-stop pressed", reacted);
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
