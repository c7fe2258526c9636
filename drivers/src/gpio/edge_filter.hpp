// Per-line edge processing shared by every GPIO backend: lost-edge
// detection and lockout debounce. Pure; unit-tested.
#pragma once

#include <cstdint>
#include <optional>

#include "emask/drivers/gpio.hpp"

namespace emask::drivers::gpio_internal {

// Lost edges: a two-level signal alternates rising/falling, so two raw
// edges of the same kind in a row mean one in between never reached us
// (uAPI v1's 16-event FIFO overflowed, or a bounce was faster than the
// kernel's read of the level). Counted, and flagged on the next delivery.
//
// Debounce (debounce_us > 0): the first edge goes out at once (no added
// latency); raw edges within debounce_us after it are held back. When the
// window has passed, settle() compares the line's real level with the last
// delivered one and emits the missing edge, stamped with the last held-back
// edge's time. Delivered edges therefore always alternate.
class EdgeFilter {
public:
    explicit EdgeFilter(std::uint32_t debounce_us = 0) : debounce_us_(debounce_us) {}

    // The level right after the request, so the first edge can be judged.
    void seed(bool level) noexcept;

    struct Decision {
        bool deliver = false;
        bool after_loss = false;
    };
    Decision on_edge(GpioEdge edge, MonotonicUs timestamp_us) noexcept;

    // Call at or after deadline() with the line's current level.
    std::optional<GpioLineEvent> settle(MonotonicUs now_us, bool level) noexcept;
    // When settle() is due; none when nothing is held back.
    std::optional<MonotonicUs> deadline() const noexcept;

    std::uint64_t suspected_lost() const noexcept { return suspected_lost_; }
    std::uint64_t debounced() const noexcept { return debounced_; }

private:
    std::uint32_t debounce_us_;
    std::optional<GpioEdge> last_raw_;
    std::optional<bool> delivered_level_;
    MonotonicUs delivered_us_ = 0;
    bool have_delivered_time_ = false;
    bool pending_ = false;
    MonotonicUs pending_us_ = 0;
    bool loss_ = false;
    std::uint64_t suspected_lost_ = 0;
    std::uint64_t debounced_ = 0;
};

}  // namespace emask::drivers::gpio_internal
