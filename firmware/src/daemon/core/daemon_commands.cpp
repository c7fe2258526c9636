// Host commands (docs/protocol.md §1.8): every one is checked against the
// state first (DaemonStateMachine::admit) and answered with exactly one Reply
// — at once, or when the device it needed has answered (set-light,
// clear-fault of a drive fault). Storage commands are answered by the storage
// thread.
#include <algorithm>
#include <cmath>

#include "daemon/common/log.hpp"
#include "daemon/core/daemon.hpp"
#include "daemon/state/light_limits.hpp"

namespace emask::firmware::daemon {

namespace hid = protocol::hid;
namespace modbus = protocol::modbus;
using drivers::monotonic_now_us;
using drivers::MonotonicUs;

void Daemon::reply(std::uint16_t request_id, hid::Opcode opcode, hid::ResultCode code) {
    hid::Reply r;
    r.request_id = request_id;
    r.opcode = opcode;
    r.result = code;
    if (!hid_->post_reply(r)) log_warning("reply_dropped", {{"opcode", hid::to_string(opcode)}});
}

void Daemon::service_commands() {
    hid::Command command;
    // Bounded per turn, so a flood of commands cannot starve the frame path.
    for (int i = 0; i < 16 && hid_->pop_command(command); ++i) handle(command);
}

void Daemon::handle(const hid::Command& command) {
    const hid::Opcode opcode = hid::opcode_of(command.args);
    const hid::ResultCode admitted = state_.admit(opcode);
    if (admitted != hid::ResultCode::kOk) {
        log_info("command_refused", {{"opcode", hid::to_string(opcode)},
                                     {"state", hid::to_string(state_.state())},
                                     {"result", hid::to_string(admitted)}});
        reply(command.request_id, opcode, admitted);
        return;
    }
    const std::uint16_t id = command.request_id;
    std::visit(
        [&](const auto& args) {
            using T = std::decay_t<decltype(args)>;
            if constexpr (std::is_same_v<T, hid::GetInfo>) {
                on_get_info(command);
            } else if constexpr (std::is_same_v<T, hid::GetStatus>) {
                reply(id, opcode, hid::ResultCode::kOk);
                publish_status(monotonic_now_us(), true);
            } else if constexpr (std::is_same_v<T, hid::StartScan>) {
                on_start_scan(id, args);
            } else if constexpr (std::is_same_v<T, hid::StartTracking>) {
                on_start_tracking(id, args);
            } else if constexpr (std::is_same_v<T, hid::SetSpots>) {
                on_set_spots(id, args);
            } else if constexpr (std::is_same_v<T, hid::Stop>) {
                on_stop(id);
            } else if constexpr (std::is_same_v<T, hid::SetLight>) {
                on_set_light(id, args);
            } else if constexpr (std::is_same_v<T, hid::ListSessions>) {
                if (!storage_->list_sessions(id, args.start_index)) reply(id, opcode, hid::ResultCode::kBusy);
            } else if constexpr (std::is_same_v<T, hid::FetchBlob>) {
                if (!storage_->fetch_blob(id, args)) reply(id, opcode, hid::ResultCode::kBusy);
            } else if constexpr (std::is_same_v<T, hid::DeleteSession>) {
                if (!storage_->delete_session(id, args.session_id)) reply(id, opcode, hid::ResultCode::kBusy);
            } else if constexpr (std::is_same_v<T, hid::ClearFault>) {
                on_clear_fault(id, args);
            }
        },
        command.args);
}

void Daemon::on_get_info(const hid::Command& command) {
    hid::InfoReply info;
    info.report_size = hid_->report_size();
    info.capabilities = hid::capability::kScan | hid::capability::kTrack | hid::capability::kLightCoax |
                        hid::capability::kLightPhoto | hid::capability::kLightLine |
                        hid::capability::kStorage;
    if (lines_->has(drivers::GpioRole::kStrobe)) info.capabilities |= hid::capability::kStrobe;
    info.max_spots = static_cast<std::uint16_t>(
        std::min<std::size_t>(kMaxTrackedSpots, hid::max_spots_per_frame(hid_->report_size())));
    auto text = [](std::string_view s) {
        s = s.substr(0, hid::kInfoTextChars);
        return hid::InfoText::from(s).value_or(hid::InfoText{});
    };
    info.firmware_version = text(options_.firmware_version);
    info.board_name = text(config_.name);
    auto r = hid::make_reply(command.request_id, hid::Opcode::kGetInfo, hid::ResultCode::kOk, info);
    if (!r) {
        reply(command.request_id, hid::Opcode::kGetInfo, hid::ResultCode::kInternalError);
        return;
    }
    if (!hid_->post_reply(r.value())) log_warning("reply_dropped", {{"opcode", "get-info"}});
}

void Daemon::on_start_scan(std::uint16_t request_id, const hid::StartScan& args) {
    if (args.columns < 16) {
        log_info("command_refused", {{"opcode", "start-scan"}, {"why", "columns < 16"}});
        reply(request_id, hid::Opcode::kStartScan, hid::ResultCode::kBadArgument);
        return;
    }
    if (!light_health_.healthy()) {
        reply(request_id, hid::Opcode::kStartScan, hid::ResultCode::kFaultActive);
        return;
    }
    const double max_speed = config_.limits.max_turntable_speed_deg_per_s;
    const bool limited = args.spin_speed_mdeg_per_s / 1000.0 > max_speed;
    begin_scan(args, "start-scan");
    if (scan_phase_ == ScanPhase::kNone) {
        reply(request_id, hid::Opcode::kStartScan, hid::ResultCode::kInternalError);
        return;
    }
    reply(request_id, hid::Opcode::kStartScan, limited ? hid::ResultCode::kLimited : hid::ResultCode::kOk);
}

void Daemon::on_start_tracking(std::uint16_t request_id, const hid::StartTracking& args) {
    const auto fail = [&](hid::ResultCode code, const std::string& why) {
        log_info("command_refused", {{"opcode", "start-tracking"}, {"why", why}});
        reply(request_id, hid::Opcode::kStartTracking, code);
    };
    const std::uint32_t period_us = 1'000'000U / args.frame_rate_hz;
    if (args.exposure_us >= period_us)
        return fail(hid::ResultCode::kBadArgument, "exposure_us >= frame period");
    if (args.max_spots > kMaxTrackedSpots || args.max_spots > hid::max_spots_per_frame(hid_->report_size())) {
        return fail(hid::ResultCode::kBadArgument, "max_spots above the tracker or report capacity");
    }
    if (args.seed_mode == hid::SeedMode::kListed && (!seeds_ready_ || seeds_.size() != args.max_spots)) {
        return fail(hid::ResultCode::kBadArgument, "listed seeds: set-spots total must equal max_spots");
    }
    if (!light_health_.healthy()) return fail(hid::ResultCode::kFaultActive, "light controller not healthy");
    track_args_ = args;
    begin_tracking_lights();
    if (track_phase_ == TrackPhase::kNone) return fail(hid::ResultCode::kInternalError, "could not start");
    reply(request_id, hid::Opcode::kStartTracking, hid::ResultCode::kOk);
}

void Daemon::on_set_spots(std::uint16_t request_id, const hid::SetSpots& args) {
    if (args.total == 0) {
        seeds_.clear();
        seeds_building_.clear();
        seeds_ready_ = false;
        seeds_expected_ = 0;
        reply(request_id, hid::Opcode::kSetSpots, hid::ResultCode::kOk);
        return;
    }
    if (args.total > kMaxTrackedSpots) {
        reply(request_id, hid::Opcode::kSetSpots, hid::ResultCode::kBadArgument);
        return;
    }
    if (args.first_index == 0) {
        seeds_building_.clear();
        seeds_expected_ = args.total;
    } else if (args.total != seeds_expected_ || args.first_index != seeds_building_.size()) {
        // Out of order: the host must start again from index 0.
        reply(request_id, hid::Opcode::kSetSpots, hid::ResultCode::kBadArgument);
        return;
    }
    for (const hid::SeedSpot& s : args.used_seeds()) {
        seeds_building_.push_back({s.id, hid::q10_to_px(s.x_q10_px), hid::q10_to_px(s.y_q10_px)});
    }
    if (seeds_building_.size() < seeds_expected_) {
        reply(request_id, hid::Opcode::kSetSpots, hid::ResultCode::kOk);
        return;
    }
    seeds_ = seeds_building_;
    seeds_ready_ = true;
    log_info("set_spots", {{"seeds", static_cast<unsigned long>(seeds_.size())}});
    if (track_phase_ == TrackPhase::kRunning && tracking_) {
        const std::string error = tracking_->reseed(seeds_);
        if (!error.empty()) {
            log_warning("set_spots", {{"error", error}});
            reply(request_id, hid::Opcode::kSetSpots, hid::ResultCode::kBadArgument);
            return;
        }
    }
    reply(request_id, hid::Opcode::kSetSpots, hid::ResultCode::kOk);
}

void Daemon::on_stop(std::uint16_t request_id) {
    if (scan_phase_ != ScanPhase::kNone && scan_phase_ != ScanPhase::kWriting) {
        finish_scan(false, "stopped by the host");
    } else if (track_phase_ != TrackPhase::kNone) {
        finish_tracking(true, "");
    } else if (state_.state() == hid::DaemonState::kHoming) {
        (void)table_->stop();
        state_.end_activity("stopped by the host", monotonic_now_us());
    } else {
        make_safe("stop");
    }
    reply(request_id, hid::Opcode::kStop, hid::ResultCode::kOk);
}

void Daemon::on_set_light(std::uint16_t request_id, const hid::SetLight& args) {
    if (pending_light_) {
        reply(request_id, hid::Opcode::kSetLight, hid::ResultCode::kBusy);
        return;
    }
    std::optional<std::uint32_t> period;
    std::optional<std::uint32_t> exposure;
    if (track_phase_ != TrackPhase::kNone) {
        period = 1'000'000U / track_args_.frame_rate_hz;
        exposure = track_args_.exposure_us;
    }
    const LimitedLight limited = limit_light(args, config_.limits, period, exposure);
    if (limited.limited) log_notice("light_limited", {{"note", limited.note}});
    const modbus::LightChannel channel = to_modbus_channel(args.channel);
    host_light_[modbus::index_of(channel)] = limited.settings;
    auto ticket = light_->apply(channel, limited.settings);
    if (!ticket) {
        reply(request_id, hid::Opcode::kSetLight, hid::ResultCode::kBusy);
        return;
    }
    // In Idle the host may switch a light on to aim the camera; the power
    // line follows the request. During tracking the session owns it.
    if (state_.state() == hid::DaemonState::kIdle) lights_gpio(args.enable);
    pending_light_ = PendingLight{*ticket, request_id, limited.limited};
}

void Daemon::on_clear_fault(std::uint16_t request_id, const hid::ClearFault& args) {
    const MonotonicUs now = monotonic_now_us();
    const std::uint32_t mask = args.mask == 0 ? state_.latched_faults() : args.mask;
    constexpr std::uint32_t kDriveBits = hid::fault::kDriveFault | hid::fault::kDriveHeartbeat;
    if ((mask & kDriveBits & state_.latched_faults()) != 0 && table_->status().faulted()) {
        // The drive must be reset and brought up again before its cause can
        // be gone: answer once it is back (or after 6 s with what remains).
        (void)table_->fault_reset();
        (void)table_->enable();
        pending_clear_ = PendingClear{request_id, args.mask, now + 6'000'000U, 0};
        return;
    }
    const auto result = state_.clear(args.mask, now);
    log_notice("clear_fault", {{"cleared", result.cleared}, {"still_active", result.still_active}});
    reply(request_id, hid::Opcode::kClearFault, result.code);
}

}  // namespace emask::firmware::daemon
