// MemoryCanNetwork: an in-process CAN bus on a simulated clock (test support).
//
// Several endpoints (each a CanBus) attach to one network and see each
// other's frames, like nodes on a wire: a frame sent at simulated time t
// reaches every other endpoint whose filters pass it, stamped t + latency,
// and becomes receivable once the clock reaches that stamp. Nothing blocks
// and nothing runs by itself: the test advances the clock and services the
// nodes, so whole CANopen sessions run deterministically in microseconds of
// real time. Faults can be injected: controller error reports, a node going
// bus-off (its sends fail, it sees the error frames), a TX queue that stays full.
//
// This is not the simcan backend (a Unix-socket bus between processes, later
// issue); it has no URL because its nodes live in the same process.
// Not thread-safe, like every CanBus. The network must outlive its endpoints.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "emask/drivers/can_bus.hpp"

namespace emask::drivers {

class MemoryCanBus;

// One frame as it went over the simulated wire (for tests that check order).
struct MemoryCanLogEntry {
    CanFrame frame{};
    MonotonicUs sent_us = 0;
    std::string sender;  // the endpoint's name
};

class MemoryCanNetwork {
public:
    explicit MemoryCanNetwork(MonotonicUs start_us = 1'000'000);
    ~MemoryCanNetwork();
    MemoryCanNetwork(const MemoryCanNetwork&) = delete;
    MemoryCanNetwork& operator=(const MemoryCanNetwork&) = delete;

    // A new node named `name` (for the log and messages). Its queue holds
    // `rx_capacity` frames; more are dropped and counted in rx_dropped.
    std::unique_ptr<MemoryCanBus> attach(std::string name, std::size_t rx_capacity = 4096);

    // The simulated clock (µs). It only moves forward: set_now_us() to an
    // earlier time is ignored.
    MonotonicUs now_us() const noexcept { return now_us_; }
    void set_now_us(MonotonicUs t) noexcept;
    void advance_us(MonotonicUs dt) noexcept { set_now_us(now_us_ + dt); }

    // Time from a send to its reception stamp at the other nodes (the wire
    // time of the frame plus controller latency), µs. Default 0.
    void set_latency_us(MonotonicUs latency) noexcept { latency_us_ = latency; }

    // Delivers an error frame to every node (their state() follows it).
    void inject_error(const CanError& error);

    // Every frame sent so far, in order (cleared by clear_log()). On by
    // default; long accuracy runs switch it off to save memory.
    const std::vector<MemoryCanLogEntry>& log() const noexcept { return log_; }
    void clear_log() { log_.clear(); }
    void set_logging(bool on) noexcept { logging_ = on; }

private:
    friend class MemoryCanBus;
    Status transmit(MemoryCanBus& sender, const CanFrame& frame);
    void detach(MemoryCanBus* bus) noexcept;

    MonotonicUs now_us_;
    MonotonicUs latency_us_ = 0;
    std::vector<MemoryCanBus*> nodes_;
    std::vector<MemoryCanLogEntry> log_;
    bool logging_ = true;
};

class MemoryCanBus final : public CanBus {
public:
    ~MemoryCanBus() override;

    const std::string& url() const noexcept override { return url_; }
    // Errors: kInvalidArgument (validate_can_frame), kDisconnected while the
    // network is bus-off, kBusy while fail_next_sends() lasts, kBadState when
    // the network is gone.
    Status send(const CanFrame& frame) override;
    // Never waits (simulated time does not pass by itself): kTimeout at once
    // when no frame has reached its stamp yet. `timeout_us` is ignored.
    Expected<CanRx> receive(std::int64_t timeout_us) override;
    int fd() const noexcept override { return -1; }
    Status set_filters(std::span<const std::uint32_t> ids) override;
    Status set_receive_own(bool enable) override {
        receive_own_ = enable;
        return Status::ok();
    }
    MonotonicUs now_us() const noexcept override;
    CanBusState state() const noexcept override { return state_; }
    CanBusStats stats() const noexcept override { return stats_; }

    const std::string& name() const noexcept { return name_; }
    // Frames queued, including those not yet receivable.
    std::size_t queued() const noexcept { return rx_.size(); }

    // This node's controller goes bus-off (on) or restarts (off): it receives
    // the matching error frame, and while off the bus every send fails with
    // kDisconnected.
    void force_bus_off(bool on);
    // The next `count` sends fail with kBusy, as a TX queue that stays full does.
    void fail_next_sends(int count) noexcept { fail_sends_ = count; }

private:
    friend class MemoryCanNetwork;
    MemoryCanBus(MemoryCanNetwork* network, std::string name, std::size_t rx_capacity);
    bool passes(const CanFrame& frame) const noexcept;
    void deliver(const CanRx& rx);

    MemoryCanNetwork* network_;
    std::string name_;
    std::string url_;
    std::size_t rx_capacity_;
    std::deque<CanRx> rx_;
    std::vector<std::uint32_t> filters_;
    bool receive_own_ = false;
    bool bus_off_ = false;
    int fail_sends_ = 0;
    CanBusState state_ = CanBusState::kErrorActive;
    CanBusStats stats_;
};

}  // namespace emask::drivers
