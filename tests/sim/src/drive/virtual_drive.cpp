#include "emask/sim/virtual_drive.hpp"

#include <cmath>
#include <cstdio>
#include <string>

#include "drive_core.hpp"
#include "emask/protocol/canopen/cob_id.hpp"

namespace emask::sim {

namespace {

drivers::Status bad(const char* option, double value, const char* range) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "drive.%s = %g: must be %s", option, value, range);
    return drivers::Status(drivers::StatusCode::kInvalidArgument, buf);
}

bool in(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }

}  // namespace

drivers::Status validate(const VirtualDriveOptions& o) {
    if (!protocol::canopen::is_valid_node_id(o.node_id)) return bad("node_id", o.node_id, "1..127");
    if (o.counts_per_turn < 360) return bad("counts_per_turn", o.counts_per_turn, ">= 360");
    if (!in(o.max_velocity_deg_per_s, 1e-3, 36'000))
        return bad("max_velocity_deg_per_s", o.max_velocity_deg_per_s, "0.001..36000");
    if (!in(o.max_accel_deg_per_s2, 1e-3, 1e6))
        return bad("max_accel_deg_per_s2", o.max_accel_deg_per_s2, "0.001..1e6");
    if (!in(o.velocity_time_constant_s, 1e-3, 10))
        return bad("velocity_time_constant_s", o.velocity_time_constant_s,
                   "0.001..10 (the 200 us physics step needs >= 1 ms)");
    if (!in(o.position_gain_per_s, 0, 1000))
        return bad("position_gain_per_s", o.position_gain_per_s, "0..1000 (0 = 1/(4 tau))");
    if (!in(o.coast_decel_deg_per_s2, 1e-3, 1e6))
        return bad("coast_decel_deg_per_s2", o.coast_decel_deg_per_s2, "0.001..1e6");
    if (!in(o.ripple_pct, 0, 50)) return bad("ripple_pct", o.ripple_pct, "0..50");
    if (!in(o.ripple_cycles_per_turn, 0, 1000))
        return bad("ripple_cycles_per_turn", o.ripple_cycles_per_turn, "0..1000");
    if (!std::isfinite(o.ripple_phase_deg)) return bad("ripple_phase_deg", o.ripple_phase_deg, "finite");
    if (!in(o.stutter_rate_per_s, 0, 100)) return bad("stutter_rate_per_s", o.stutter_rate_per_s, "0..100");
    if (!in(o.stutter_depth_pct, 0, 100)) return bad("stutter_depth_pct", o.stutter_depth_pct, "0..100");
    if (!in(o.stutter_duration_ms, 1, 10'000))
        return bad("stutter_duration_ms", o.stutter_duration_ms, "1..10000");
    if (!std::isfinite(o.home_switch_start_deg))
        return bad("home_switch_start_deg", o.home_switch_start_deg, "finite");
    if (!(o.home_switch_width_deg > 0 && o.home_switch_width_deg < 360))
        return bad("home_switch_width_deg", o.home_switch_width_deg, "> 0 and < 360");
    if (!std::isfinite(o.initial_angle_deg) || std::fabs(o.initial_angle_deg) > 360.0 * 1000)
        return bad("initial_angle_deg", o.initial_angle_deg, "within +-360000");
    if (o.truth_period_us == 0 || o.truth_period_us > 10'000)
        return bad("truth_period_us", o.truth_period_us, "1..10000");
    if (o.following_error_fault_ms == 0) return bad("following_error_fault_ms", 0, "> 0");
    return drivers::Status::ok();
}

drivers::Expected<std::unique_ptr<VirtualDrive>> VirtualDrive::create(World& world,
                                                                      const VirtualDriveOptions& options) {
    if (drivers::Status s = validate(options); !s) return s;
    return std::unique_ptr<VirtualDrive>(new VirtualDrive(std::make_unique<DriveCore>(world, options)));
}

VirtualDrive::VirtualDrive(std::unique_ptr<DriveCore> core) : core_(std::move(core)) {}
VirtualDrive::~VirtualDrive() = default;

void VirtualDrive::attach(CanSend send) { core_->attach(std::move(send)); }
void VirtualDrive::on_frame(const CanFrame& frame, drivers::MonotonicUs t_us) {
    core_->on_frame(frame, t_us);
}
void VirtualDrive::tick(drivers::MonotonicUs now_us) { core_->tick(now_us); }

std::optional<protocol::canopen::NmtState> VirtualDrive::nmt_state() const noexcept {
    return core_->nmt_state();
}
protocol::canopen::cia402::PowerState VirtualDrive::power_state() const noexcept {
    return core_->power_state();
}
std::uint16_t VirtualDrive::statusword() const noexcept { return core_->statusword(); }
std::uint16_t VirtualDrive::controlword() const noexcept { return core_->controlword(); }
std::int8_t VirtualDrive::mode_display() const noexcept { return core_->mode_display(); }
std::int32_t VirtualDrive::position_actual_counts() const noexcept { return core_->position_actual_counts(); }
double VirtualDrive::encoder_offset_counts() const noexcept { return core_->encoder_offset_counts(); }
double VirtualDrive::angle_deg() const noexcept { return core_->angle_deg(); }
double VirtualDrive::velocity_deg_per_s() const noexcept { return core_->velocity_deg_per_s(); }
bool VirtualDrive::home_switch_active() const noexcept { return core_->home_switch_active(); }
std::uint16_t VirtualDrive::last_error_code() const noexcept { return core_->last_error_code(); }
std::uint64_t VirtualDrive::emcy_sent() const noexcept { return core_->emcy_sent(); }
std::uint64_t VirtualDrive::heartbeats_sent() const noexcept { return core_->heartbeats_sent(); }
std::uint64_t VirtualDrive::tpdos_sent() const noexcept { return core_->tpdos_sent(); }

}  // namespace emask::sim
