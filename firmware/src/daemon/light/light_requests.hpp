// LightRequestQueue: the control loop's requests to the light worker.
//
// Not a plain BoundedQueue because all_off() is a safety request with
// different rules: it is never refused, it jumps the queue, and it discards
// the applies queued before it (running them after the lights were switched
// off would switch them on again). Applies queued after it keep their order
// and run after it. Several all_off() calls before the worker gets to them
// are coalesced into one Modbus all-off that answers every ticket.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <vector>

#include "emask/protocol/modbus/light_channel.hpp"
#include "emask/protocol/modbus/light_state.hpp"

namespace emask::firmware::daemon {

struct LightRequest {
    enum class Kind : std::uint8_t { kApply, kAllOff };
    Kind kind = Kind::kApply;
    // kApply:
    std::uint64_t ticket = 0;
    protocol::modbus::LightChannel channel = protocol::modbus::LightChannel::kCoax;
    protocol::modbus::ChannelSettings settings;
    // kAllOff:
    std::vector<std::uint64_t> all_off_tickets;  // every all_off() coalesced into this one
    std::vector<std::uint64_t> discarded;        // tickets of the applies it discarded
};

class LightRequestQueue {
public:
    // Room for `apply_capacity` (>= 1) applies; all-offs need no slot.
    explicit LightRequestQueue(std::size_t apply_capacity);
    LightRequestQueue(const LightRequestQueue&) = delete;
    LightRequestQueue& operator=(const LightRequestQueue&) = delete;

    // False when the applies fill the queue or it is closed.
    bool push_apply(std::uint64_t ticket, protocol::modbus::LightChannel channel,
                    const protocol::modbus::ChannelSettings& settings);
    // Moves every queued apply to the discarded list and queues the all-off
    // ahead of any later apply. Never refused.
    void push_all_off(std::uint64_t ticket);

    // The next request, all-offs first, waiting up to `timeout`. False on
    // timeout or once closed.
    bool pop_for(LightRequest& out, std::chrono::microseconds timeout);

    // Wakes the worker; pop_for() returns false from then on and pushes are
    // refused (the worker is stopping).
    void close();

    std::size_t queued_applies() const;

private:
    struct Apply {
        std::uint64_t ticket = 0;
        protocol::modbus::LightChannel channel = protocol::modbus::LightChannel::kCoax;
        protocol::modbus::ChannelSettings settings;
    };

    mutable std::mutex mutex_;
    std::condition_variable filled_;
    std::vector<Apply> slots_;
    std::size_t head_ = 0;
    std::size_t size_ = 0;
    std::vector<std::uint64_t> all_off_tickets_;  // pending all-offs
    std::vector<std::uint64_t> discarded_;        // applies they discarded, not yet reported
    bool closed_ = false;
};

}  // namespace emask::firmware::daemon
