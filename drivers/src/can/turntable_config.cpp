#include <cmath>
#include <cstdio>
#include <string>

#include "emask/drivers/turntable_config.hpp"
#include "emask/drivers/turntable_status.hpp"

namespace emask::drivers {
namespace {

Status bad(std::string_view key, const char* field, const std::string& value, const char* why) {
    return Status(StatusCode::kInvalidArgument, std::string(key) + "." + field + " = " + value + ": " + why);
}

std::string num(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

bool positive(double v) noexcept { return std::isfinite(v) && v > 0; }

}  // namespace

Status validate(const TurntableConfig& c, std::string_view key) {
    if (c.node_id < 1 || c.node_id > 127)
        return bad(key, "node_id", std::to_string(c.node_id), "must be 1..127");
    if (c.master_node_id < 1 || c.master_node_id > 127)
        return bad(key, "master_node_id", std::to_string(c.master_node_id), "must be 1..127");
    if (c.master_node_id == c.node_id)
        return bad(key, "master_node_id", std::to_string(c.master_node_id), "must differ from node_id");
    if (c.counts_per_turn < 360)
        return bad(key, "counts_per_turn", std::to_string(c.counts_per_turn), "must be at least 360");
    if (c.sync_period_us < 1000 || c.sync_period_us > 1'000'000)
        return bad(key, "sync_period_us", std::to_string(c.sync_period_us), "must be 1000..1000000");
    if (c.drive_heartbeat_ms == 0)
        return bad(key, "drive_heartbeat_ms", "0", "must be > 0 (the master watches the drive's heartbeat)");
    if (c.heartbeat_timeout_ms <= c.drive_heartbeat_ms)
        return bad(key, "heartbeat_timeout_ms", std::to_string(c.heartbeat_timeout_ms),
                   "must exceed drive_heartbeat_ms");
    if (c.master_timeout_ms != 0 &&
        (c.master_heartbeat_ms == 0 || c.master_timeout_ms <= c.master_heartbeat_ms))
        return bad(key, "master_timeout_ms", std::to_string(c.master_timeout_ms),
                   "must be 0 or exceed master_heartbeat_ms (> 0)");
    if (!positive(c.max_velocity_deg_per_s))
        return bad(key, "max_velocity_deg_per_s", num(c.max_velocity_deg_per_s), "must be > 0");
    if (!positive(c.acceleration_deg_per_s2))
        return bad(key, "acceleration_deg_per_s2", num(c.acceleration_deg_per_s2), "must be > 0");
    if (!positive(c.profile_velocity_deg_per_s) || c.profile_velocity_deg_per_s > c.max_velocity_deg_per_s)
        return bad(key, "profile_velocity_deg_per_s", num(c.profile_velocity_deg_per_s),
                   "must be > 0 and at most max_velocity_deg_per_s");
    if (!positive(c.homing_speed_deg_per_s) || c.homing_speed_deg_per_s > c.max_velocity_deg_per_s)
        return bad(key, "homing_speed_deg_per_s", num(c.homing_speed_deg_per_s),
                   "must be > 0 and at most max_velocity_deg_per_s");
    if (!positive(c.homing_zero_speed_deg_per_s) || c.homing_zero_speed_deg_per_s > c.max_velocity_deg_per_s)
        return bad(key, "homing_zero_speed_deg_per_s", num(c.homing_zero_speed_deg_per_s),
                   "must be > 0 and at most max_velocity_deg_per_s");
    if (!positive(c.in_position_window_deg))
        return bad(key, "in_position_window_deg", num(c.in_position_window_deg), "must be > 0");
    if (!positive(c.standstill_deg_per_s))
        return bad(key, "standstill_deg_per_s", num(c.standstill_deg_per_s), "must be > 0");
    const struct {
        const char* name;
        std::uint32_t value;
    } timeouts[] = {{"sdo_timeout_ms", c.sdo_timeout_ms},
                    {"boot_timeout_ms", c.boot_timeout_ms},
                    {"state_timeout_ms", c.state_timeout_ms},
                    {"mode_timeout_ms", c.mode_timeout_ms},
                    {"set_point_timeout_ms", c.set_point_timeout_ms},
                    {"move_timeout_ms", c.move_timeout_ms},
                    {"homing_timeout_ms", c.homing_timeout_ms}};
    for (const auto& t : timeouts)
        if (t.value == 0) return bad(key, t.name, "0", "must be > 0");
    if (c.pdo_timeout_us != 0 && c.pdo_timeout_us <= c.sync_period_us)
        return bad(key, "pdo_timeout_us", std::to_string(c.pdo_timeout_us),
                   "must be 0 or exceed sync_period_us");
    if (c.max_tpdo_latency_us > c.sync_period_us)
        return bad(key, "max_tpdo_latency_us", std::to_string(c.max_tpdo_latency_us),
                   "must not exceed sync_period_us (the next SYNC would be ambiguous)");
    if (c.fault_reset_attempts == 0) return bad(key, "fault_reset_attempts", "0", "must be > 0");
    if (c.history_capacity < 16)
        return bad(key, "history_capacity", std::to_string(c.history_capacity), "must be at least 16");
    return Status::ok();
}

AngleHistoryConfig angle_history_config(const TurntableConfig& c) noexcept {
    AngleHistoryConfig h;
    h.capacity = c.history_capacity;
    h.counts_per_turn = c.counts_per_turn;
    h.position_wraps_per_turn = c.position_wraps_per_turn;
    h.max_extrapolation_us = c.max_extrapolation_us != 0 ? c.max_extrapolation_us : 2 * c.sync_period_us;
    h.max_gap_us = c.max_gap_us != 0 ? c.max_gap_us : 5 * c.sync_period_us;
    h.interpolation = c.interpolation;
    return h;
}

const char* to_string(TurntablePhase phase) noexcept {
    switch (phase) {
        case TurntablePhase::kIdle: return "idle";
        case TurntablePhase::kResetting: return "resetting";
        case TurntablePhase::kProbing: return "probing";
        case TurntablePhase::kConfiguring: return "configuring";
        case TurntablePhase::kStarting: return "starting";
        case TurntablePhase::kRunning: return "running";
        case TurntablePhase::kFailed: return "failed";
    }
    return "unknown";
}

const char* to_string(TurntableActivity activity) noexcept {
    switch (activity) {
        case TurntableActivity::kIdle: return "idle";
        case TurntableActivity::kEnabling: return "enabling";
        case TurntableActivity::kDisabling: return "disabling";
        case TurntableActivity::kFaultResetting: return "fault-resetting";
        case TurntableActivity::kChangingMode: return "changing-mode";
        case TurntableActivity::kSpinning: return "spinning";
        case TurntableActivity::kMoving: return "moving";
        case TurntableActivity::kHoming: return "homing";
        case TurntableActivity::kStopping: return "stopping";
        case TurntableActivity::kQuickStopping: return "quick-stopping";
    }
    return "unknown";
}

const char* to_string(TurntableFault fault) noexcept {
    switch (fault) {
        case TurntableFault::kNone: return "none";
        case TurntableFault::kNoResponse: return "no-response";
        case TurntableFault::kNotADrive: return "not-a-drive";
        case TurntableFault::kSdoAbort: return "sdo-abort";
        case TurntableFault::kSdoTimeout: return "sdo-timeout";
        case TurntableFault::kNodeReset: return "node-reset";
        case TurntableFault::kNmtState: return "nmt-state";
        case TurntableFault::kHeartbeatLost: return "heartbeat-lost";
        case TurntableFault::kPdoTimeout: return "pdo-timeout";
        case TurntableFault::kEmergency: return "emergency";
        case TurntableFault::kDriveFault: return "drive-fault";
        case TurntableFault::kFaultPersists: return "fault-persists";
        case TurntableFault::kStateTimeout: return "state-timeout";
        case TurntableFault::kModeTimeout: return "mode-timeout";
        case TurntableFault::kSetPointTimeout: return "set-point-timeout";
        case TurntableFault::kMoveTimeout: return "move-timeout";
        case TurntableFault::kHomingError: return "homing-error";
        case TurntableFault::kHomingTimeout: return "homing-timeout";
        case TurntableFault::kBusOff: return "bus-off";
        case TurntableFault::kPdoError: return "pdo-error";
    }
    return "unknown";
}

}  // namespace emask::drivers
