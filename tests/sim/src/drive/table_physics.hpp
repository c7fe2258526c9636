// The turntable with a person on it, as the drive's motor sees it: a
// velocity loop with first-order lag and a torque (acceleration) limit, speed
// ripple as a function of the angle, random stutter events, coasting when
// unpowered, and a jam (stall) fault. Pure: time advances only by step().
// Units: encoder counts (double, sub-count precision) and seconds.
// Equations: docs/sim/drive.md "Physics".
#pragma once

#include <cstdint>
#include <random>

namespace emask::sim {

struct TablePhysicsParams {
    double counts_per_turn = 1 << 20;
    double max_velocity_counts_per_s = 0;  // commands are clamped to ± this
    double max_accel_counts_per_s2 = 0;    // |dv/dt| never exceeds this
    double time_constant_s = 0.05;         // τ of the velocity loop
    double coast_decel_counts_per_s2 = 0;  // friction with the motor off
    double ripple_fraction = 0;            // A: amplitude relative to the command
    double ripple_cycles_per_turn = 3;     // k
    double ripple_phase_rad = 0;           // φ
    double stutter_rate_per_s = 0;         // λ of the Poisson process (0 = off)
    double stutter_depth_fraction = 0;     // D: deepest dip; each event draws 0.5..1 of it
    double stutter_duration_s = 0.08;      // T_s
};

class TablePhysics {
public:
    TablePhysics(const TablePhysicsParams& params, std::uint64_t seed, double initial_counts);

    // Advances by dt_s. `powered`: the motor follows `command_counts_per_s`
    // through the loop; otherwise the table coasts down. `stalled`: the table
    // is jammed and does not move at all (velocity 0 at once).
    void step(double dt_s, double command_counts_per_s, bool powered, bool stalled);

    double position_counts() const noexcept { return position_; }
    double velocity_counts_per_s() const noexcept { return velocity_; }
    // The factors applied to the command in the last step (1 = none).
    double ripple_factor() const noexcept { return ripple_factor_; }
    double stutter_factor() const noexcept { return stutter_factor_; }
    std::uint64_t stutter_events() const noexcept { return stutter_events_; }
    const TablePhysicsParams& params() const noexcept { return p_; }

private:
    void update_stutter(double dt_s, bool moving);

    TablePhysicsParams p_;
    std::mt19937_64 rng_;
    double position_;
    double velocity_ = 0;
    double time_s_ = 0;
    double next_stutter_s_ = 0;
    bool stutter_active_ = false;
    double stutter_start_s_ = 0;
    double stutter_depth_ = 0;
    double ripple_factor_ = 1;
    double stutter_factor_ = 1;
    std::uint64_t stutter_events_ = 0;
};

}  // namespace emask::sim
