// Timeouts of HidEndpoint calls (-1 forever, 0 no wait, > 0 at most that
// many ms) turned into poll() arguments against one deadline, so that EINTR
// and spurious wake-ups never stretch a call beyond its timeout.
#pragma once

#include <cstdint>

#include "emask/drivers/clock.hpp"
#include "emask/drivers/status.hpp"

namespace emask::drivers {

class HidWaitDeadline {
public:
    explicit HidWaitDeadline(std::int32_t timeout_ms) noexcept
        : forever_(timeout_ms < 0),
          end_us_(monotonic_now_us() + static_cast<MonotonicUs>(timeout_ms > 0 ? timeout_ms : 0) * 1000U) {}

    // The poll() timeout for what is left: -1 when waiting forever, 0 once the
    // deadline has passed, else the rest rounded up (so that poll never wakes
    // just before the deadline and spins with 0).
    int remaining_ms() const noexcept {
        if (forever_) return -1;
        const MonotonicUs now = monotonic_now_us();
        if (now >= end_us_) return 0;
        return static_cast<int>((end_us_ - now + 999U) / 1000U);
    }

private:
    bool forever_;
    MonotonicUs end_us_;
};

// receive()'s "nothing arrived in time": routine for a poll loop, so the
// message is short enough for the string's inline buffer and never allocates.
inline Status hid_receive_timeout() { return Status(StatusCode::kTimeout, "no report"); }

}  // namespace emask::drivers
