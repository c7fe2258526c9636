#include <algorithm>
#include <array>

#include "emask/drivers/can_bus_memory.hpp"

namespace emask::drivers {

MemoryCanNetwork::MemoryCanNetwork(MonotonicUs start_us) : now_us_(start_us) {}

MemoryCanNetwork::~MemoryCanNetwork() {
    for (MemoryCanBus* node : nodes_) node->network_ = nullptr;
}

std::unique_ptr<MemoryCanBus> MemoryCanNetwork::attach(std::string name, std::size_t rx_capacity) {
    std::unique_ptr<MemoryCanBus> bus(new MemoryCanBus(this, std::move(name), rx_capacity));
    nodes_.push_back(bus.get());
    return bus;
}

void MemoryCanNetwork::set_now_us(MonotonicUs t) noexcept {
    if (t > now_us_) now_us_ = t;
}

void MemoryCanNetwork::detach(MemoryCanBus* bus) noexcept {
    nodes_.erase(std::remove(nodes_.begin(), nodes_.end(), bus), nodes_.end());
}

void MemoryCanNetwork::inject_error(const CanError& error) {
    CanRx rx;
    std::array<std::uint8_t, 8> data{};
    rx.frame.can_id = encode_can_error(error, data);
    rx.frame.len = 8;
    rx.frame.data = data;
    rx.timestamp_us = now_us_;
    rx.error = error;
    for (MemoryCanBus* node : nodes_) node->deliver(rx);
}

Status MemoryCanNetwork::transmit(MemoryCanBus& sender, const CanFrame& frame) {
    if (logging_) log_.push_back({frame, now_us_, sender.name_});
    CanRx rx;
    rx.frame = frame;
    rx.timestamp_us = now_us_ + latency_us_;
    for (MemoryCanBus* node : nodes_) {
        if (node == &sender) continue;
        if (node->passes(frame)) node->deliver(rx);
    }
    if (sender.receive_own_ && sender.passes(frame)) {
        rx.own = true;
        sender.deliver(rx);
    }
    return Status::ok();
}

MemoryCanBus::MemoryCanBus(MemoryCanNetwork* network, std::string name, std::size_t rx_capacity)
    : network_(network), name_(std::move(name)), url_("memory:" + name_), rx_capacity_(rx_capacity) {}

MemoryCanBus::~MemoryCanBus() {
    if (network_ != nullptr) network_->detach(this);
}

MonotonicUs MemoryCanBus::now_us() const noexcept { return network_ != nullptr ? network_->now_us() : 0; }

Status MemoryCanBus::send(const CanFrame& frame) {
    if (Status s = validate_can_frame(frame); !s) return s.prefix(url_);
    if (network_ == nullptr) return Status(StatusCode::kBadState, url_ + ": the network is gone");
    if (bus_off_) {
        ++stats_.tx_failed;
        return Status(StatusCode::kDisconnected, url_ + ": CAN controller is bus-off");
    }
    if (fail_sends_ > 0) {
        --fail_sends_;
        ++stats_.tx_failed;
        return Status(StatusCode::kBusy, url_ + ": CAN TX queue stays full (ENOBUFS)");
    }
    ++stats_.frames_sent;
    return network_->transmit(*this, frame);
}

Expected<CanRx> MemoryCanBus::receive(std::int64_t /*timeout_us*/) {
    if (rx_.empty() || rx_.front().timestamp_us > now_us())
        return Status(StatusCode::kTimeout, url_ + ": no CAN frame");
    CanRx rx = rx_.front();
    rx_.pop_front();
    if (rx.error) {
        state_ = next_can_bus_state(state_, *rx.error);
        ++stats_.error_frames;
    } else {
        ++stats_.frames_received;
    }
    return rx;
}

Status MemoryCanBus::set_filters(std::span<const std::uint32_t> ids) {
    for (const std::uint32_t id : ids) {
        const bool eff = (id & kCanEffFlag) != 0;
        if ((id & (kCanRtrFlag | kCanErrFlag)) != 0 ||
            (id & ~kCanEffFlag) > (eff ? kCanEffMask : kCanSffMask))
            return Status(StatusCode::kInvalidArgument,
                          url_ + ": CAN filter id does not fit a data frame id");
    }
    filters_.assign(ids.begin(), ids.end());
    return Status::ok();
}

bool MemoryCanBus::passes(const CanFrame& frame) const noexcept {
    if (filters_.empty()) return true;
    // Exact match including the EFF and RTR flags, as the SocketCAN masks do.
    const std::uint32_t id = frame.can_id & (kCanEffFlag | kCanRtrFlag | kCanEffMask);
    return std::find(filters_.begin(), filters_.end(), id) != filters_.end();
}

void MemoryCanBus::deliver(const CanRx& rx) {
    if (rx_.size() >= rx_capacity_) {
        ++stats_.rx_dropped;
        return;
    }
    rx_.push_back(rx);
}

void MemoryCanBus::force_bus_off(bool on) {
    bus_off_ = on;
    CanError e;
    e.classes = on ? can_err::kBusOff : can_err::kRestarted;
    CanRx rx;
    std::array<std::uint8_t, 8> data{};
    rx.frame.can_id = encode_can_error(e, data);
    rx.frame.len = 8;
    rx.frame.data = data;
    rx.timestamp_us = now_us();
    rx.error = e;
    deliver(rx);
}

}  // namespace emask::drivers
