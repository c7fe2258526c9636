// StrobeScheduler: predicts exposures from the frame history and places one
// STROBE pulse in each (docs/firmware-state.md "Strobe timing").
#include "daemon/state/strobe_timing.hpp"

#include <algorithm>
#include <cmath>

namespace emask::firmware::daemon {

namespace {

// Differences of u64 stamps as signed values: the fit works relative to the
// newest point so that doubles keep sub-microsecond precision however long
// the daemon has been running.
double signed_diff(std::uint64_t a, std::uint64_t b) noexcept {
    return static_cast<double>(static_cast<std::int64_t>(a - b));
}

}  // namespace

void StrobeScheduler::configure(std::uint32_t frame_period_us, std::uint32_t exposure_us,
                                std::uint32_t pulse_width_us, std::uint32_t lead_us) {
    nominal_period_us_ = std::max<std::uint32_t>(frame_period_us, 1);
    exposure_us_ = exposure_us;
    width_us_ = std::min(pulse_width_us, exposure_us);
    lead_us_ = lead_us;
    reset();
}

void StrobeScheduler::reset() {
    next_ = 0;
    count_ = 0;
    weight_ = 0;
    mean_x_ = 0;
    mean_y_ = 0;
    cxx_ = 0;
    cxy_ = 0;
    offset_us_ = 0;
    slope_us_ = nominal_period_us_;
}

double StrobeScheduler::period_us() const noexcept { return locked() ? slope_us_ : nominal_period_us_; }

const StrobeScheduler::Point& StrobeScheduler::newest() const noexcept {
    return ring_[(next_ + kHistoryFrames - 1) % kHistoryFrames];
}

void StrobeScheduler::on_frame(std::uint64_t sequence, drivers::MonotonicUs mid_exposure_us) {
    if (count_ > 0) {
        const Point last = newest();
        bool fits = sequence > last.sequence && mid_exposure_us > last.mid_us;
        if (fits) {
            // With one point the line is the nominal period through it.
            const double k = signed_diff(sequence, last.sequence);
            const double predicted = (count_ >= 2 ? offset_us_ : 0.0) + period_us() * k;
            const double residual = signed_diff(mid_exposure_us, last.mid_us) - predicted;
            fits = std::fabs(residual) <= period_us() / 4.0;
        }
        if (!fits) reset();  // a restarted or re-timed camera: start a new fit from this frame
    }
    const Point point{sequence, mid_exposure_us};
    if (count_ == 0) anchor_ = point;
    add_to_period_fit(point);
    ring_[next_] = point;
    next_ = (next_ + 1) % kHistoryFrames;
    count_ = std::min(count_ + 1, kHistoryFrames);
    if (count_ >= 2) refit();
}

void StrobeScheduler::add_to_period_fit(const Point& point) noexcept {
    // Weighted Welford update: decay the old weight, then add the point with weight 1. Centred
    // moments keep full precision however many frames have been fitted.
    const double x = signed_diff(point.sequence, anchor_.sequence);
    const double y = signed_diff(point.mid_us, anchor_.mid_us);
    constexpr double kDecay = 1.0 - 1.0 / kPeriodWindowFrames;
    const double kept = weight_ * kDecay;
    const double total = kept + 1.0;
    const double dx = x - mean_x_;
    const double dy = y - mean_y_;
    cxx_ = cxx_ * kDecay + kept / total * dx * dx;
    cxy_ = cxy_ * kDecay + kept / total * dx * dy;
    mean_x_ += dx / total;
    mean_y_ += dy / total;
    weight_ = total;
}

void StrobeScheduler::refit() noexcept {
    // Sequences and times strictly increase since the reset, so cxx_ > 0 and the slope > 0.
    slope_us_ = cxy_ / cxx_;
    // The phase: the line of that slope through the centroid of the last kHistoryFrames points.
    const Point origin = newest();
    double sum_x = 0;
    double sum_y = 0;
    for (std::size_t i = 0; i < count_; ++i) {
        const Point& p = ring_[(next_ + kHistoryFrames - 1 - i) % kHistoryFrames];
        sum_x += signed_diff(p.sequence, origin.sequence);
        sum_y += signed_diff(p.mid_us, origin.mid_us);
    }
    const double n = static_cast<double>(count_);
    offset_us_ = sum_y / n - slope_us_ * (sum_x / n);
}

std::optional<double> StrobeScheduler::predicted_mid_exposure_us(std::uint64_t sequence) const noexcept {
    if (!locked()) return std::nullopt;
    const Point& origin = newest();
    return static_cast<double>(origin.mid_us) + offset_us_ +
           slope_us_ * signed_diff(sequence, origin.sequence);
}

std::optional<StrobePulse> StrobeScheduler::next_pulse(drivers::MonotonicUs now_us) const noexcept {
    if (!locked() || !(slope_us_ > 0)) return std::nullopt;
    const Point& origin = newest();
    // Rise of frame origin + k, relative to origin.mid_us: mid - W/2 - lead is start + (E - W)/2 - lead.
    const double base = offset_us_ - static_cast<double>(width_us_) / 2.0 - static_cast<double>(lead_us_);
    const double now_rel = signed_diff(now_us, origin.mid_us);
    auto k = static_cast<std::int64_t>(std::floor((now_rel - base) / slope_us_)) + 1;
    auto rise_rel = [&](std::int64_t frame) {
        return std::llround(base + slope_us_ * static_cast<double>(frame));
    };
    // Rounding may land the rise on or before now: take the next frame then.
    while (static_cast<double>(rise_rel(k)) <= now_rel) ++k;

    const std::int64_t rise = rise_rel(k);
    const std::int64_t next_rise = rise_rel(k + 1);
    std::int64_t fall = rise + std::max<std::int64_t>(width_us_, kMinHighUs);
    fall = std::min(fall, next_rise - static_cast<std::int64_t>(kMinLowUs));
    fall = std::max(fall, rise + 1);  // only a period under kMinLowUs + 1 us gets here
    return StrobePulse{origin.mid_us + static_cast<std::uint64_t>(rise),
                       origin.mid_us + static_cast<std::uint64_t>(fall),
                       origin.sequence + static_cast<std::uint64_t>(k)};
}

}  // namespace emask::firmware::daemon
