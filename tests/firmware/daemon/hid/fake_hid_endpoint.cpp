#include "fake_hid_endpoint.hpp"

#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <thread>

namespace emask::firmware::daemon::testing {

FakeHost::FakeHost() : readable_(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {}

void FakeHost::set_mode(Mode mode) {
    std::lock_guard<std::mutex> lock(mutex_);
    mode_ = mode;
}
void FakeHost::set_accept_delay(std::chrono::microseconds delay) {
    std::lock_guard<std::mutex> lock(mutex_);
    accept_delay_ = delay;
}
void FakeHost::fail_next_sends(int count) {
    std::lock_guard<std::mutex> lock(mutex_);
    fail_next_ = count;
}
void FakeHost::set_expose_fd(bool expose) {
    std::lock_guard<std::mutex> lock(mutex_);
    expose_fd_ = expose;
}
void FakeHost::hold() {
    std::lock_guard<std::mutex> lock(mutex_);
    held_ = true;
}
void FakeHost::release() {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        held_ = false;
    }
    changed_.notify_all();
}

void FakeHost::push_report(std::vector<std::uint8_t> report) {
    std::lock_guard<std::mutex> lock(mutex_);
    inbound_.push_back(std::move(report));
    const std::uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = ::write(readable_.get(), &one, sizeof one);
}

std::vector<SentReport> FakeHost::sent() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return sent_;
}
std::size_t FakeHost::sent_count() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return sent_.size();
}
int FakeHost::sends_entered() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return sends_entered_;
}
int FakeHost::send_calls() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return send_calls_;
}
int FakeHost::receive_calls() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return receive_calls_;
}

bool FakeHost::wait_for_sent(const std::function<bool(const std::vector<SentReport>&)>& done,
                             std::chrono::milliseconds timeout) const {
    std::unique_lock<std::mutex> lock(mutex_);
    return changed_.wait_for(lock, timeout, [&] { return done(sent_); });
}

drivers::Status FakeHidEndpoint::send(std::span<const std::uint8_t> report, std::int32_t timeout_ms) {
    if (drivers::Status bad = drivers::validate_outgoing_report(report, size_, drivers::HidSide::kDevice);
        !bad) {
        return bad;
    }
    FakeHost& host = *host_;
    std::unique_lock<std::mutex> lock(host.mutex_);
    ++host.send_calls_;
    ++host.sends_entered_;
    host.changed_.wait_for(lock, std::chrono::seconds{2}, [&] { return !host.held_; });
    if (host.mode_ == FakeHost::Mode::kDisconnected) {
        ++host.stats_.reports_not_delivered;
        return {drivers::StatusCode::kDisconnected, "fake:hid: no host"};
    }
    if (host.fail_next_ > 0 || host.mode_ == FakeHost::Mode::kNotReading) {
        if (host.fail_next_ > 0) --host.fail_next_;
        ++host.stats_.reports_not_delivered;
        lock.unlock();
        std::this_thread::sleep_for(std::chrono::milliseconds{std::max(timeout_ms, 0)});
        return {drivers::StatusCode::kTimeout, "fake:hid: the host has not collected the previous report"};
    }
    const std::chrono::microseconds delay = host.accept_delay_;
    lock.unlock();
    if (delay.count() > 0) std::this_thread::sleep_for(delay);
    lock.lock();
    ++host.stats_.reports_sent;
    host.sent_.push_back({{report.begin(), report.end()}, Clock::now()});
    lock.unlock();
    host.changed_.notify_all();
    return {};
}

drivers::Expected<std::size_t> FakeHidEndpoint::receive(std::span<std::uint8_t> buffer, std::int32_t) {
    FakeHost& host = *host_;
    std::lock_guard<std::mutex> lock(host.mutex_);
    ++host.receive_calls_;
    if (host.mode_ == FakeHost::Mode::kDisconnected) {
        return drivers::Status{drivers::StatusCode::kDisconnected, "fake:hid: no host"};
    }
    if (host.inbound_.empty()) return drivers::Status{drivers::StatusCode::kTimeout, "no report"};
    std::vector<std::uint8_t> report = std::move(host.inbound_.front());
    host.inbound_.pop_front();
    if (host.inbound_.empty()) {
        std::uint64_t count = 0;
        [[maybe_unused]] const ssize_t n = ::read(host.readable_.get(), &count, sizeof count);
    }
    std::copy_n(report.begin(), std::min(report.size(), buffer.size()), buffer.begin());
    if (report.size() != report_bytes()) {
        ++host.stats_.reports_malformed;
        return drivers::check_received_length(report.size(), size_);
    }
    ++host.stats_.reports_received;
    return report.size();
}

int FakeHidEndpoint::fd() const noexcept {
    std::lock_guard<std::mutex> lock(host_->mutex_);
    if (!host_->expose_fd_ || host_->mode_ == FakeHost::Mode::kDisconnected) return -1;
    return host_->readable_.get();
}

drivers::HidLinkState FakeHidEndpoint::state() const noexcept {
    std::lock_guard<std::mutex> lock(host_->mutex_);
    return host_->mode_ == FakeHost::Mode::kDisconnected ? drivers::HidLinkState::kNoPeer
                                                         : drivers::HidLinkState::kUp;
}

drivers::HidEndpointStats FakeHidEndpoint::stats() const noexcept {
    std::lock_guard<std::mutex> lock(host_->mutex_);
    return host_->stats_;
}

}  // namespace emask::firmware::daemon::testing
