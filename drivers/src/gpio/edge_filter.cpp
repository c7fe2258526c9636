#include "gpio/edge_filter.hpp"

namespace emask::drivers::gpio_internal {

void EdgeFilter::seed(bool level) noexcept {
    delivered_level_ = level;
    last_raw_ = level ? GpioEdge::kRising : GpioEdge::kFalling;
}

EdgeFilter::Decision EdgeFilter::on_edge(GpioEdge edge, MonotonicUs timestamp_us) noexcept {
    if (last_raw_ && *last_raw_ == edge) {
        ++suspected_lost_;
        loss_ = true;
    }
    last_raw_ = edge;
    const bool level = edge == GpioEdge::kRising;
    if (debounce_us_ != 0) {
        const bool in_lockout = have_delivered_time_ && timestamp_us < delivered_us_ + debounce_us_;
        if (in_lockout || (delivered_level_ && *delivered_level_ == level)) {
            ++debounced_;
            pending_ = in_lockout;
            pending_us_ = timestamp_us;
            return {};
        }
    }
    delivered_level_ = level;
    delivered_us_ = timestamp_us;
    have_delivered_time_ = true;
    pending_ = false;
    Decision d{true, loss_};
    loss_ = false;
    return d;
}

std::optional<MonotonicUs> EdgeFilter::deadline() const noexcept {
    if (!pending_) return std::nullopt;
    return delivered_us_ + debounce_us_;
}

std::optional<GpioLineEvent> EdgeFilter::settle(MonotonicUs now_us, bool level) noexcept {
    const auto due = deadline();
    if (!due || now_us < *due) return std::nullopt;
    pending_ = false;
    if (delivered_level_ && *delivered_level_ == level) return std::nullopt;
    delivered_level_ = level;
    delivered_us_ = pending_us_;
    last_raw_ = level ? GpioEdge::kRising : GpioEdge::kFalling;
    GpioLineEvent e;
    e.edge = level ? GpioEdge::kRising : GpioEdge::kFalling;
    e.timestamp_us = pending_us_;
    return e;
}

}  // namespace emask::drivers::gpio_internal
