#include "daemon/core/turntable_worker.hpp"

#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>

#include "daemon/common/log.hpp"

namespace emask::firmware::daemon {

using drivers::MonotonicUs;

TurntableWorker::TurntableWorker(std::unique_ptr<drivers::CanBus> bus, const drivers::TurntableConfig& config)
    : config_(config), bus_(std::move(bus)), wake_(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {}

drivers::Expected<std::unique_ptr<TurntableWorker>> TurntableWorker::start(
    std::unique_ptr<drivers::CanBus> bus, const drivers::TurntableConfig& config,
    std::string_view config_key) {
    std::unique_ptr<TurntableWorker> worker(new TurntableWorker(std::move(bus), config));
    if (!worker->wake_) return drivers::Status::from_errno(errno, "eventfd");
    auto table = drivers::Turntable::create(*worker->bus_, config, config_key);
    if (!table) return table.status();
    worker->table_ = std::move(table.value());
    if (drivers::Status s = worker->table_->start(); !s) return s;
    worker->thread_ = std::thread([w = worker.get()] { w->run(); });
    return worker;
}

TurntableWorker::~TurntableWorker() {
    stopping_.store(true);
    const std::uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = ::write(wake_.get(), &one, sizeof one);
    if (thread_.joinable()) thread_.join();
}

void TurntableWorker::run() {
    while (!stopping_.load(std::memory_order_relaxed)) {
        int timeout_ms = 10;
        {
            std::lock_guard<std::mutex> lock(mutex_);
            const MonotonicUs next = table_->master().next_deadline_us();
            const MonotonicUs now = bus_->now_us();
            if (next <= now) {
                timeout_ms = 0;
            } else if (next - now < 10'000) {
                timeout_ms = static_cast<int>((next - now + 999) / 1000);
            }
        }
        std::array<pollfd, 2> fds{{{bus_->fd(), POLLIN, 0}, {wake_.get(), POLLIN, 0}}};
        const int n = ::poll(fds.data(), fds.size(), timeout_ms);
        if (n < 0 && errno != EINTR) {
            log_error("can_poll", {{"error", std::strerror(errno)}});
            continue;
        }
        if (fds[1].revents & POLLIN) {
            std::uint64_t count = 0;
            [[maybe_unused]] const ssize_t r = ::read(wake_.get(), &count, sizeof count);
        }
        std::lock_guard<std::mutex> lock(mutex_);
        if (drivers::Status s = table_->service(); !s && s.message() != bus_error_) {
            bus_error_ = s.message();
            bus_error_new_ = true;
        }
    }
}

template <typename Command>
drivers::Status TurntableWorker::command(Command&& c) {
    drivers::Status s;
    {
        std::lock_guard<std::mutex> lock(mutex_);
        s = c(*table_);
    }
    // The command may have moved a deadline: let the thread recompute it.
    const std::uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = ::write(wake_.get(), &one, sizeof one);
    return s;
}

drivers::Status TurntableWorker::enable() {
    return command([](drivers::Turntable& t) { return t.enable(); });
}
drivers::Status TurntableWorker::spin(double deg_per_s) {
    return command([deg_per_s](drivers::Turntable& t) { return t.spin(deg_per_s); });
}
drivers::Status TurntableWorker::move_to(double deg) {
    return command([deg](drivers::Turntable& t) { return t.move_to(deg); });
}
drivers::Status TurntableWorker::home() {
    return command([](drivers::Turntable& t) { return t.home(); });
}
drivers::Status TurntableWorker::stop() {
    return command([](drivers::Turntable& t) { return t.stop(); });
}
drivers::Status TurntableWorker::quick_stop() {
    return command([](drivers::Turntable& t) { return t.quick_stop(); });
}
drivers::Status TurntableWorker::fault_reset() {
    return command([](drivers::Turntable& t) { return t.fault_reset(); });
}

drivers::TurntableStatus TurntableWorker::status() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return table_->status();
}

drivers::AngleAt TurntableWorker::angle_at(MonotonicUs timestamp_us) const {
    std::lock_guard<std::mutex> lock(mutex_);
    return table_->angle_at(timestamp_us);
}

std::string TurntableWorker::take_bus_error() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!bus_error_new_) return {};
    bus_error_new_ = false;
    return bus_error_;
}

}  // namespace emask::firmware::daemon
