// When to raise the STROBE line (docs/firmware-state.md "Strobe timing").
//
// The light controller fires one pulse of strobe_width_us on each rising
// edge of the STROBE GPIO line (modbus kTriggeredPulse). The camera
// free-runs, and the daemon only learns a frame's timing when it arrives
// (after readout), so it predicts the next exposures from the frame history
// and raises STROBE just before each one.
//
// Pure and allocation-free: the history is a fixed ring, so on_frame() and
// next_pulse() may be called from the frame path.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

#include "emask/drivers/clock.hpp"

namespace emask::firmware::daemon {

struct StrobePulse {
    drivers::MonotonicUs rise_us;  // write STROBE high at this time
    drivers::MonotonicUs fall_us;  // write STROBE low again; < the next pulse's rise_us
    std::uint64_t for_sequence;    // the camera frame whose exposure the pulse lights
};

class StrobeScheduler {
public:
    static constexpr std::size_t kHistoryFrames = 32;      // points in the phase fit
    static constexpr double kPeriodWindowFrames = 1024.0;  // memory of the period estimate (~17 s at 60 Hz)
    static constexpr std::uint32_t kMinHighUs = 100;       // shortest STROBE high time (a visible edge)
    static constexpr std::uint32_t kMinLowUs = 100;  // STROBE low at least this long before the next rise
    static constexpr std::uint32_t kDefaultLeadUs = 50;

    // frame_period_us: nominal 1/frame rate (>= 1); exposure_us; pulse_width_us (clamped to <=
    // exposure); lead_us: how early the GPIO edge is raised to cover the GPIO write latency. The
    // pulse is centred in the exposure: rise = start + (E - W)/2 - lead. fall = rise + max(W,
    // 100 us) but always before the next rise (the line must be low again for the next edge).
    // Forgets the phase (reset()).
    void configure(std::uint32_t frame_period_us, std::uint32_t exposure_us, std::uint32_t pulse_width_us,
                   std::uint32_t lead_us = kDefaultLeadUs);
    void reset();  // forget the phase

    // Every delivered frame: its sequence (gaps = dropped frames) and mid-exposure time. Estimates
    // period and phase by a least-squares line through the (sequence, mid-exposure) points: the
    // phase from the last 32, the period (slope) from every point since the last reset with
    // exponential forgetting (kPeriodWindowFrames). With a few dozen points that is the plain least-squares
    // line (the forgetting barely weighs); the longer period baseline is what keeps the prediction within 15
    // us under +-30 us stamp jitter, where the 32-point slope alone strays by up to ~20 us. A point more than
    // 1/4 period off the line (e.g. a stalled camera restarting), or one whose sequence or time does not
    // increase, resets the fit and starts a new one from it.
    void on_frame(std::uint64_t sequence, drivers::MonotonicUs mid_exposure_us);

    bool locked() const noexcept { return count_ >= 2; }  // at least 2 frames fit
    double period_us() const noexcept;                    // the estimate (nominal until locked)
    std::size_t fitted_frames() const noexcept { return count_; }

    // The predicted mid-exposure time of frame `sequence`; nullopt until locked.
    std::optional<double> predicted_mid_exposure_us(std::uint64_t sequence) const noexcept;

    // The next pulse whose rise is strictly after now_us; nullopt until locked.
    std::optional<StrobePulse> next_pulse(drivers::MonotonicUs now_us) const noexcept;

private:
    struct Point {
        std::uint64_t sequence = 0;
        drivers::MonotonicUs mid_us = 0;
    };
    void add_to_period_fit(const Point& point) noexcept;
    void refit() noexcept;
    const Point& newest() const noexcept;

    std::uint32_t nominal_period_us_ = 16'667;
    std::uint32_t exposure_us_ = 0;
    std::uint32_t width_us_ = 0;
    std::uint32_t lead_us_ = kDefaultLeadUs;

    std::array<Point, kHistoryFrames> ring_{};
    std::size_t next_ = 0;   // ring slot the next point goes to
    std::size_t count_ = 0;  // points in the ring
    // Exponentially weighted least-squares moments of all points since the reset, relative to the
    // first of them (anchor_): total weight, means and centred co-moments. For the slope only.
    Point anchor_{};
    double weight_ = 0;
    double mean_x_ = 0;
    double mean_y_ = 0;
    double cxx_ = 0;
    double cxy_ = 0;
    // The fit, relative to the newest point: mid(newest + k) = newest.mid_us + offset_us_ + slope_us_ * k.
    double offset_us_ = 0;
    double slope_us_ = 16'667;
};

}  // namespace emask::firmware::daemon
