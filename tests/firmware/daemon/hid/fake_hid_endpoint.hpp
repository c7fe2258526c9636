// A device-side HidEndpoint whose host is scripted by the test: it accepts
// reports (optionally as slowly as a polling host), times out (the host is
// not reading), or is disconnected (no host), and delivers Command reports
// the test queues. The HidService owns the endpoint; the test keeps the
// shared FakeHost to steer it and to see what was sent.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "emask/drivers/hid_endpoint.hpp"
#include "emask/drivers/unique_fd.hpp"

namespace emask::firmware::daemon::testing {

using Clock = std::chrono::steady_clock;

struct SentReport {
    std::vector<std::uint8_t> bytes;
    Clock::time_point at;
};

class FakeHost {
public:
    enum class Mode : std::uint8_t {
        kReading,       // every report is taken (after accept_delay)
        kNotReading,    // send() waits its timeout, then kTimeout
        kDisconnected,  // send()/receive() fail at once with kDisconnected, state kNoPeer
    };

    FakeHost();

    void set_mode(Mode mode);
    void set_accept_delay(std::chrono::microseconds delay);
    void fail_next_sends(int count);  // the next `count` sends time out, whatever the mode
    void set_expose_fd(bool expose);  // false: fd() is -1 (a backend without a descriptor)
    // While held, send() blocks (at most 2 s) until release(): the HID
    // thread stops inside its current send, so the test can queue work.
    void hold();
    void release();

    // Host to device.
    void push_report(std::vector<std::uint8_t> report);

    std::vector<SentReport> sent() const;
    std::size_t sent_count() const;
    int sends_entered() const;
    int send_calls() const;
    int receive_calls() const;

    // Waits (at most `timeout`) until `done(sent())` holds.
    bool wait_for_sent(const std::function<bool(const std::vector<SentReport>&)>& done,
                       std::chrono::milliseconds timeout = std::chrono::milliseconds{2000}) const;

private:
    friend class FakeHidEndpoint;

    mutable std::mutex mutex_;
    mutable std::condition_variable changed_;
    Mode mode_ = Mode::kReading;
    std::chrono::microseconds accept_delay_{0};
    int fail_next_ = 0;
    bool expose_fd_ = true;
    bool held_ = false;
    std::deque<std::vector<std::uint8_t>> inbound_;
    std::vector<SentReport> sent_;
    int sends_entered_ = 0;
    int send_calls_ = 0;
    int receive_calls_ = 0;
    drivers::HidEndpointStats stats_{};
    drivers::UniqueFd readable_;  // eventfd, readable while inbound_ is not empty
};

class FakeHidEndpoint final : public drivers::HidEndpoint {
public:
    FakeHidEndpoint(std::shared_ptr<FakeHost> host, drivers::ReportSize size)
        : host_(std::move(host)), size_(size) {}

    const std::string& url() const noexcept override { return url_; }
    drivers::HidSide side() const noexcept override { return drivers::HidSide::kDevice; }
    drivers::ReportSize report_size() const noexcept override { return size_; }
    drivers::Status send(std::span<const std::uint8_t> report, std::int32_t timeout_ms) override;
    drivers::Expected<std::size_t> receive(std::span<std::uint8_t> buffer, std::int32_t timeout_ms) override;
    int fd() const noexcept override;
    drivers::HidLinkState state() const noexcept override;
    drivers::Status reopen() override { return {}; }
    drivers::HidEndpointStats stats() const noexcept override;

private:
    std::shared_ptr<FakeHost> host_;
    drivers::ReportSize size_;
    std::string url_ = "fake:hid";
};

}  // namespace emask::firmware::daemon::testing
