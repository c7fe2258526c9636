#include "table_physics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace emask::sim {

namespace {

double draw_gap_s(std::mt19937_64& rng, double rate_per_s) {
    if (rate_per_s <= 0) return INFINITY;
    // Inverse-CDF exponential from a 53-bit uniform: identical on every
    // standard library, unlike std::exponential_distribution.
    const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;
    return -std::log1p(-u) / rate_per_s;
}

double draw_unit(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

}  // namespace

TablePhysics::TablePhysics(const TablePhysicsParams& params, std::uint64_t seed, double initial_counts)
    : p_(params), rng_(seed), position_(initial_counts) {
    next_stutter_s_ = draw_gap_s(rng_, p_.stutter_rate_per_s);
}

void TablePhysics::update_stutter(double dt_s, bool moving) {
    time_s_ += dt_s;
    if (stutter_active_) {
        const double phase = (time_s_ - stutter_start_s_) / p_.stutter_duration_s;
        if (phase >= 1.0) {
            stutter_active_ = false;
        } else {
            const double s = std::sin(std::numbers::pi * phase);
            stutter_factor_ = 1.0 - stutter_depth_ * s * s;
            return;
        }
    }
    stutter_factor_ = 1.0;
    // Events come only while the table turns: a stutter is the person's
    // weight shifting against the motion (friction, a foot catching).
    if (!moving) {
        if (time_s_ > next_stutter_s_) next_stutter_s_ = time_s_ + draw_gap_s(rng_, p_.stutter_rate_per_s);
        return;
    }
    if (time_s_ >= next_stutter_s_) {
        stutter_active_ = true;
        stutter_start_s_ = time_s_;
        stutter_depth_ = p_.stutter_depth_fraction * (0.5 + 0.5 * draw_unit(rng_));
        ++stutter_events_;
        next_stutter_s_ = time_s_ + p_.stutter_duration_s + draw_gap_s(rng_, p_.stutter_rate_per_s);
    }
}

void TablePhysics::step(double dt_s, double command_counts_per_s, bool powered, bool stalled) {
    if (!(dt_s > 0)) return;
    const double command =
        std::clamp(command_counts_per_s, -p_.max_velocity_counts_per_s, p_.max_velocity_counts_per_s);
    update_stutter(dt_s, powered && std::fabs(command) > 0);
    const double theta = 2 * std::numbers::pi * position_ / p_.counts_per_turn;
    ripple_factor_ =
        1.0 + p_.ripple_fraction * std::sin(p_.ripple_cycles_per_turn * theta + p_.ripple_phase_rad);
    if (stalled) {  // a jam: no motion whatever the motor does
        velocity_ = 0;
        return;
    }
    double accel = 0;
    if (powered) {
        const double target = command * ripple_factor_ * stutter_factor_;
        accel = std::clamp((target - velocity_) / p_.time_constant_s, -p_.max_accel_counts_per_s2,
                           p_.max_accel_counts_per_s2);
    } else if (velocity_ != 0) {
        // Coasting: friction decelerates to rest and no further.
        accel =
            -std::copysign(std::min(p_.coast_decel_counts_per_s2, std::fabs(velocity_) / dt_s), velocity_);
    }
    position_ += velocity_ * dt_s + 0.5 * accel * dt_s * dt_s;
    velocity_ += accel * dt_s;
}

}  // namespace emask::sim
