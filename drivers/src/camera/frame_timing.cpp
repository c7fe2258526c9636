#include "camera/frame_timing.hpp"

#include <limits>

namespace emask::drivers::camera_internal {

MonotonicUs mid_exposure_us(const StampedExposure& stamp) noexcept {
    const MonotonicUs half_exposure = stamp.exposure_us / 2U;
    if (stamp.source == TimestampSource::kStartOfExposure) return stamp.timestamp_us + half_exposure;
    const MonotonicUs back = static_cast<MonotonicUs>(stamp.readout_us) + half_exposure;
    return stamp.timestamp_us > back ? stamp.timestamp_us - back : 0U;
}

SequenceTracker::Step SequenceTracker::next(std::uint32_t raw) noexcept {
    if (!started_) {
        started_ = true;
        last_raw_ = raw;
        sequence_ = raw;
        return {sequence_, 0};
    }
    const std::uint32_t delta = raw - last_raw_;  // modulo 2^32: wraps cleanly
    last_raw_ = raw;
    if (delta != 0 && delta <= std::numeric_limits<std::uint32_t>::max() / 2U) {
        sequence_ += delta;
        return {sequence_, delta - 1U};
    }
    ++resyncs_;
    ++sequence_;
    return {sequence_, 0};
}

}  // namespace emask::drivers::camera_internal
