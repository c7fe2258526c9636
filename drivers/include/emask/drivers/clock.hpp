// The device's one time base: CLOCK_MONOTONIC, in microseconds.
//
// Camera buffer timestamps (V4L2 MONOTONIC, libcamera SensorTimestamp as
// actually delivered), GPIO edge events (kernel >= 5.7), SocketCAN SO_TIMESTAMP
// converted from realtime, and HID CentroidFrame timestamps are all expressed
// on this clock so they can be compared directly.
#pragma once

#include <time.h>

#include <cstdint>

namespace emask::drivers {

using MonotonicUs = std::uint64_t;

inline MonotonicUs monotonic_now_us() noexcept {
    timespec ts{};
    ::clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<MonotonicUs>(ts.tv_sec) * 1'000'000U + static_cast<MonotonicUs>(ts.tv_nsec) / 1000U;
}

inline MonotonicUs timespec_to_us(const timespec& ts) noexcept {
    return static_cast<MonotonicUs>(ts.tv_sec) * 1'000'000U + static_cast<MonotonicUs>(ts.tv_nsec) / 1000U;
}

}  // namespace emask::drivers
