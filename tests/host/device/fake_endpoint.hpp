// A scripted device end for DeviceClient unit tests: a HidEndpoint (host
// side, N = 64) whose send() hands each Command to the test's responder, and
// whose receive() gives back the input reports the responder queued, each at
// the time it was queued for (so a reply can come late).
#pragma once

#include <chrono>
#include <deque>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "emask/drivers/clock.hpp"
#include "emask/drivers/hid_endpoint.hpp"
#include "emask/protocol/hid/hid.hpp"

namespace emask::host::device::testing {

namespace ph = protocol::hid;

class FakeEndpoint final : public drivers::HidEndpoint {
public:
    using Responder = std::function<void(const ph::Command&, FakeEndpoint&)>;

    explicit FakeEndpoint(Responder responder) : responder_(std::move(responder)) {}

    // Queues an input report, delivered no earlier than `delay` from now.
    template <typename T>
    void push(const T& value, std::chrono::milliseconds delay = std::chrono::milliseconds(0)) {
        std::vector<std::uint8_t> report(64);
        if (!ph::encode(value, report).ok()) throw std::runtime_error("fake endpoint: encode failed");
        push_raw(std::move(report), delay);
    }
    void push_raw(std::vector<std::uint8_t> report,
                  std::chrono::milliseconds delay = std::chrono::milliseconds(0)) {
        const drivers::MonotonicUs at =
            drivers::monotonic_now_us() + static_cast<drivers::MonotonicUs>(delay.count()) * 1000;
        // Kept in delivery order; equal times stay in push order.
        auto it = queue_.end();
        while (it != queue_.begin() && std::prev(it)->at_us > at) --it;
        queue_.insert(it, Pending{at, std::move(report)});
    }

    // Every command the client sent, decoded.
    std::vector<ph::Command> sent;

    const std::string& url() const noexcept override { return url_; }
    drivers::HidSide side() const noexcept override { return drivers::HidSide::kHost; }
    drivers::ReportSize report_size() const noexcept override { return ph::ReportSize::kFullSpeed; }
    drivers::Status send(std::span<const std::uint8_t> report, std::int32_t) override {
        if (Status s = drivers::validate_outgoing_report(report, report_size(), side()); !s) return s;
        auto cmd = ph::decode_command(report);
        if (!cmd.ok()) return drivers::Status::ok();  // the device would answer malformed; not scripted here
        sent.push_back(*cmd);
        if (responder_) responder_(*cmd, *this);
        return drivers::Status::ok();
    }
    drivers::Expected<std::size_t> receive(std::span<std::uint8_t> buffer, std::int32_t timeout_ms) override {
        const drivers::MonotonicUs deadline =
            drivers::monotonic_now_us() + static_cast<drivers::MonotonicUs>(std::max(timeout_ms, 0)) * 1000;
        for (;;) {
            if (!queue_.empty() && queue_.front().at_us <= drivers::monotonic_now_us()) {
                std::vector<std::uint8_t> r = std::move(queue_.front().report);
                queue_.pop_front();
                std::copy(r.begin(), r.end(), buffer.begin());
                return r.size();
            }
            if (drivers::monotonic_now_us() >= deadline)
                return drivers::Status(drivers::StatusCode::kTimeout, "nothing");
            std::this_thread::sleep_for(std::chrono::microseconds(200));
        }
    }
    int fd() const noexcept override { return -1; }
    drivers::HidLinkState state() const noexcept override { return drivers::HidLinkState::kUp; }
    drivers::Status reopen() override { return drivers::Status::ok(); }
    drivers::HidEndpointStats stats() const noexcept override { return {}; }

private:
    using Status = drivers::Status;
    struct Pending {
        drivers::MonotonicUs at_us;
        std::vector<std::uint8_t> report;
    };
    Responder responder_;
    std::deque<Pending> queue_;
    std::string url_ = "fake:";
};

// An empty Reply to `cmd` with `result`.
inline ph::Reply reply_to(const ph::Command& cmd, ph::ResultCode result = ph::ResultCode::kOk) {
    ph::Reply r;
    r.request_id = cmd.request_id;
    r.opcode = ph::opcode_of(cmd.args);
    r.result = result;
    return r;
}

}  // namespace emask::host::device::testing
