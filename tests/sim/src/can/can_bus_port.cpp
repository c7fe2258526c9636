// The virtual drive on a real CAN bus (can_bus_port.hpp).
#include "emask/sim/can_bus_port.hpp"

#include <atomic>
#include <cstdio>
#include <thread>

#include "emask/drivers/can_bus.hpp"

namespace emask::sim {
namespace {

using drivers::monotonic_now_us;
using drivers::MonotonicUs;
using drivers::Status;
using drivers::StatusCode;

constexpr std::int64_t kTickPeriodUs = 1000;  // CanNode: tick() at least every 1 ms

}  // namespace

struct CanBusPort::Impl {
    CanBusPortOptions options;
    std::unique_ptr<drivers::CanBus> bus;
    std::vector<std::shared_ptr<CanNode>> nodes;
    std::atomic<bool> stop{false};
    std::atomic<std::uint64_t> frames_received{0}, frames_sent{0}, send_failures{0}, receive_errors{0};
    bool send_failing = false;  // one log line per outage, not one per frame
    bool receive_failing = false;
    std::thread thread;

    void send(const CanFrame& frame) {
        const Status s = bus->send(frame);
        if (s) {
            frames_sent.fetch_add(1);
            if (send_failing) std::fprintf(stderr, "emask-sim: %s: sending again\n", options.url.c_str());
            send_failing = false;
            return;
        }
        send_failures.fetch_add(1);
        if (!send_failing)
            std::fprintf(stderr, "emask-sim: %s: the drive's frames are lost: %s\n", options.url.c_str(),
                         s.message().c_str());
        send_failing = true;
    }

    void run() {
        MonotonicUs next_tick = monotonic_now_us();
        while (!stop.load(std::memory_order_relaxed)) {
            const MonotonicUs now = monotonic_now_us();
            if (now >= next_tick) {
                for (auto& n : nodes) n->tick(now);
                next_tick = now + kTickPeriodUs;
            }
            const std::int64_t wait = static_cast<std::int64_t>(next_tick > now ? next_tick - now : 0);
            auto rx = bus->receive(wait);
            if (rx) {
                if (receive_failing)
                    std::fprintf(stderr, "emask-sim: %s: receiving again\n", options.url.c_str());
                receive_failing = false;
                // Error frames are the controller's, not a node's: nothing for the drive.
                if (rx->own || rx->error) continue;
                frames_received.fetch_add(1);
                for (auto& n : nodes) {
                    n->on_frame(rx->frame, rx->timestamp_us);
                    n->tick(monotonic_now_us());
                }
                continue;
            }
            if (rx.status().code() == StatusCode::kTimeout) continue;
            // The interface went down (ip link set vcan0 down): keep ticking
            // the drive (its heartbeat consumer times out, as a real one would)
            // and read again; the socket works again once the link is up.
            receive_errors.fetch_add(1);
            if (!receive_failing)
                std::fprintf(stderr, "emask-sim: %s: %s\n", options.url.c_str(),
                             rx.status().message().c_str());
            receive_failing = true;
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
    }
};

drivers::Expected<std::unique_ptr<CanBusPort>> CanBusPort::start(
    const CanBusPortOptions& options, std::vector<std::shared_ptr<CanNode>> nodes) {
    if (nodes.empty())
        return Status(StatusCode::kInvalidArgument, options.config_key + ": a CAN port with no nodes");
    for (const auto& n : nodes)
        if (!n)
            return Status(StatusCode::kInvalidArgument, options.config_key + ": a null CanNode was attached");
    auto bus = drivers::open_can_bus(options.url, options.config_key);
    if (!bus) return bus.status();

    auto impl = std::make_unique<Impl>();
    impl->options = options;
    impl->bus = std::move(*bus);
    impl->nodes = std::move(nodes);
    Impl* raw = impl.get();
    for (auto& n : raw->nodes) n->attach([raw](const CanFrame& frame) { raw->send(frame); });
    raw->thread = std::thread([raw] { raw->run(); });
    return std::unique_ptr<CanBusPort>(new CanBusPort(std::move(impl)));
}

CanBusPort::CanBusPort(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

CanBusPort::~CanBusPort() {
    impl_->stop.store(true);
    if (impl_->thread.joinable()) impl_->thread.join();
}

std::vector<std::pair<std::string, std::string>> CanBusPort::endpoints() const {
    return {{"can", impl_->options.url}};
}

CanBusPortStats CanBusPort::stats() const noexcept {
    return {impl_->frames_received.load(), impl_->frames_sent.load(), impl_->send_failures.load(),
            impl_->receive_errors.load()};
}

}  // namespace emask::sim
