#include "emask/drivers/angle_history.hpp"

#include <cmath>

namespace emask::drivers {

const char* to_string(AngleError error) noexcept {
    switch (error) {
        case AngleError::kOk: return "ok";
        case AngleError::kEmpty: return "no position sample yet";
        case AngleError::kTooOld: return "older than the position history";
        case AngleError::kTooNew: return "too far past the newest position sample";
        case AngleError::kGap: return "inside a gap of lost position samples";
    }
    return "unknown";
}

AngleHistory::AngleHistory(const AngleHistoryConfig& config) : config_(config) {
    if (config_.capacity < 2) config_.capacity = 2;
    if (config_.counts_per_turn == 0) config_.counts_per_turn = 1;
    ring_.resize(config_.capacity);
}

void AngleHistory::clear() noexcept {
    head_ = 0;
    size_ = 0;
}

const AngleHistory::Sample& AngleHistory::sample(std::size_t i) const noexcept {
    return ring_[(head_ + i) % ring_.size()];
}

MonotonicUs AngleHistory::oldest_us() const noexcept { return sample(0).t_us; }
MonotonicUs AngleHistory::newest_us() const noexcept { return sample(size_ - 1).t_us; }
std::int64_t AngleHistory::newest_counts() const noexcept { return sample(size_ - 1).counts; }

double AngleHistory::counts_to_deg(std::int64_t counts) const noexcept {
    return static_cast<double>(counts) * 360.0 / static_cast<double>(config_.counts_per_turn);
}

double AngleHistory::wrap_deg(double deg) noexcept {
    double w = std::fmod(deg, 360.0);
    if (w < 0) w += 360.0;
    if (w >= 360.0) w = 0;  // fmod of a tiny negative rounds up to 360
    return w;
}

bool AngleHistory::push(MonotonicUs timestamp_us, std::int32_t raw) noexcept {
    if (size_ > 0 && timestamp_us <= newest_us()) {
        ++stats_.out_of_order;
        return false;
    }
    std::int64_t counts = raw;
    if (size_ > 0) {
        std::int64_t delta = 0;
        if (config_.position_wraps_per_turn) {
            // Shortest way round a counter of counts_per_turn values.
            const std::int64_t m = config_.counts_per_turn;
            delta = (static_cast<std::int64_t>(raw) - static_cast<std::int64_t>(last_raw_)) % m;
            if (delta < 0) delta += m;
            if (delta >= m - m / 2) delta -= m;
        } else {
            // Modular difference of the free-running 32-bit counter.
            delta = static_cast<std::int32_t>(static_cast<std::uint32_t>(raw) -
                                              static_cast<std::uint32_t>(last_raw_));
        }
        counts = newest_counts() + delta;
    }
    last_raw_ = raw;
    const Sample s{timestamp_us, counts};
    if (size_ < ring_.size()) {
        ring_[(head_ + size_) % ring_.size()] = s;
        ++size_;
    } else {
        ring_[head_] = s;  // overwrite the oldest
        head_ = (head_ + 1) % ring_.size();
        ++stats_.overwritten;
    }
    ++stats_.samples;
    return true;
}

AngleAt AngleHistory::make(double counts, double counts_per_us, bool extrapolated) const noexcept {
    AngleAt a;
    a.error = AngleError::kOk;
    const double per_count = 360.0 / static_cast<double>(config_.counts_per_turn);
    a.angle_deg = counts * per_count;
    a.wrapped_deg = wrap_deg(a.angle_deg);
    a.velocity_deg_per_s = counts_per_us * 1e6 * per_count;
    a.extrapolated = extrapolated;
    return a;
}

double AngleHistory::slope(std::size_t i) const noexcept {
    // The derivative at sample i of the parabola through three neighbouring
    // samples (centred where possible, one-sided at the ends): exact for
    // constant acceleration, on any spacing. Samples across a gap are not
    // used; with only two usable samples it is their secant.
    const auto usable = [this](std::size_t a, std::size_t b) {
        return sample(b).t_us - sample(a).t_us <= config_.max_gap_us;
    };
    std::size_t first = i;
    std::size_t last = i;
    while (last - first < 2) {
        const bool can_left = first > 0 && usable(first - 1, first);
        const bool can_right = last + 1 < size_ && usable(last, last + 1);
        // Prefer the side that keeps i central.
        if (can_left && (i - first <= last - i || !can_right))
            --first;
        else if (can_right)
            ++last;
        else
            break;
    }
    if (last == first) return 0;
    const Sample& s0 = sample(first);
    const Sample& si = sample(i);
    if (last - first == 1) {
        const Sample& s1 = sample(last);
        return static_cast<double>(s1.counts - s0.counts) / static_cast<double>(s1.t_us - s0.t_us);
    }
    const Sample& s1 = sample(first + 1);
    const Sample& s2 = sample(last);
    // Times relative to sample i, positions relative to s1: small, exact doubles.
    const auto rel_t = [&si](const Sample& s) {
        return static_cast<double>(static_cast<std::int64_t>(s.t_us) - static_cast<std::int64_t>(si.t_us));
    };
    const double t0 = rel_t(s0), t1 = rel_t(s1), t2 = rel_t(s2);
    const double p0 = static_cast<double>(s0.counts - s1.counts);
    const double p2 = static_cast<double>(s2.counts - s1.counts);
    // Lagrange basis derivatives at x = 0 (sample i); p1 = 0 drops out.
    const double d0 = (-t1 - t2) / ((t0 - t1) * (t0 - t2));
    const double d2 = (-t0 - t1) / ((t2 - t0) * (t2 - t1));
    return p0 * d0 + p2 * d2;
}

AngleAt AngleHistory::at(MonotonicUs t) const noexcept {
    AngleAt fail;
    if (size_ == 0) return fail;  // kEmpty
    const Sample& oldest = sample(0);
    const Sample& newest = sample(size_ - 1);
    if (t < oldest.t_us) {
        fail.error = AngleError::kTooOld;
        return fail;
    }
    if (t >= newest.t_us) {
        const MonotonicUs ahead = t - newest.t_us;
        if (ahead == 0)
            return make(static_cast<double>(newest.counts), size_ > 1 ? slope(size_ - 1) : 0, false);
        if (ahead > config_.max_extrapolation_us || size_ < 2) {
            fail.error = AngleError::kTooNew;
            return fail;
        }
        const Sample& prev = sample(size_ - 2);
        if (newest.t_us - prev.t_us > config_.max_gap_us) {
            fail.error = AngleError::kGap;
            return fail;
        }
        const double v =
            static_cast<double>(newest.counts - prev.counts) / static_cast<double>(newest.t_us - prev.t_us);
        return make(static_cast<double>(newest.counts) + v * static_cast<double>(ahead), v, true);
    }
    // The last sample at or before t: oldest.t <= t < newest.t, so 0 <= lo < size-1.
    std::size_t lo = 0;
    std::size_t hi = size_ - 1;
    while (hi - lo > 1) {
        const std::size_t mid = lo + (hi - lo) / 2;
        if (sample(mid).t_us <= t)
            lo = mid;
        else
            hi = mid;
    }
    const Sample& s0 = sample(lo);
    const Sample& s1 = sample(lo + 1);
    const MonotonicUs span = s1.t_us - s0.t_us;
    if (span > config_.max_gap_us) {
        fail.error = AngleError::kGap;
        return fail;
    }
    const double h = static_cast<double>(span);
    const double dp = static_cast<double>(s1.counts - s0.counts);  // relative to s0: keeps precision
    const double s = static_cast<double>(t - s0.t_us) / h;
    if (config_.interpolation == AngleInterpolation::kLinear)
        return make(static_cast<double>(s0.counts) + dp * s, dp / h, false);

    const double m0 = slope(lo) * h;  // tangents scaled to the interval
    const double m1 = slope(lo + 1) * h;
    const double s2 = s * s;
    const double s3 = s2 * s;
    const double p = (s3 - 2 * s2 + s) * m0 + (-2 * s3 + 3 * s2) * dp + (s3 - s2) * m1;
    const double dp_ds = (3 * s2 - 4 * s + 1) * m0 + (-6 * s2 + 6 * s) * dp + (3 * s2 - 2 * s) * m1;
    return make(static_cast<double>(s0.counts) + p, dp_ds / h, false);
}

}  // namespace emask::drivers
