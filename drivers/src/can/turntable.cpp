#include "emask/drivers/turntable.hpp"

#include <poll.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <string>

namespace emask::drivers {

Expected<std::unique_ptr<Turntable>> Turntable::create(CanBus& bus, const TurntableConfig& config,
                                                       std::string_view config_key) {
    if (Status s = validate(config, config_key); !s) return s;
    return std::unique_ptr<Turntable>(new Turntable(bus, config));
}

Status Turntable::start() {
    if (Status s = bus_.set_filters(master_.filter_ids()); !s) return s;
    // Own frames pass the same filters, so only our SYNC comes back.
    if (Status s = bus_.set_receive_own(true); !s) return s;
    return after(master_.start(bus_.now_us()));
}

Status Turntable::flush() {
    Status first;
    CanFrame frame;
    while (master_.pop_frame(frame)) {
        Status s = bus_.send(frame);
        if (!s) {
            master_.on_bus_error(s, bus_.now_us());
            if (first) first = std::move(s);
        }
    }
    return first;
}

Status Turntable::after(Status command) {
    Status sent = flush();
    if (!command) return command;
    return sent;
}

Status Turntable::service() {
    Status first;
    // Bounded, so a flooded bus cannot starve the timers.
    for (int i = 0; i < 1024; ++i) {
        auto rx = bus_.receive(0);
        if (!rx) {
            if (rx.status().code() != StatusCode::kTimeout) {
                master_.on_bus_error(rx.status(), bus_.now_us());
                first = rx.status();
            }
            break;
        }
        master_.on_rx(*rx);
    }
    master_.tick(bus_.now_us());
    Status sent = flush();
    if (first) return sent;
    return first;
}

Status Turntable::poll(std::int64_t timeout_us) {
    if (bus_.fd() >= 0 && timeout_us > 0) {
        const MonotonicUs now = bus_.now_us();
        const MonotonicUs deadline = master_.next_deadline_us();
        std::int64_t wait = timeout_us;
        if (deadline <= now)
            wait = 0;
        else if (deadline - now < static_cast<MonotonicUs>(wait))
            wait = static_cast<std::int64_t>(deadline - now);
        if (wait > 0) {
            timespec ts{static_cast<time_t>(wait / 1'000'000), static_cast<long>(wait % 1'000'000) * 1000};
            pollfd p{bus_.fd(), POLLIN, 0};
            if (::ppoll(&p, 1, &ts, nullptr) < 0 && errno != EINTR)
                return Status::from_errno(errno, bus_.url() + ": ppoll");
        }
    }
    return service();
}

Status Turntable::run_until(const std::function<bool(const TurntableStatus&)>& done, std::int64_t timeout_us,
                            std::string_view what) {
    if (bus_.fd() < 0)
        return Status(StatusCode::kUnsupported,
                      bus_.url() + ": run_until needs a bus that can wait (simulated time?)");
    const MonotonicUs deadline =
        bus_.now_us() + static_cast<MonotonicUs>(std::max<std::int64_t>(timeout_us, 0));
    while (true) {
        (void)poll(10'000);  // failures reach the master, which faults: checked below
        const TurntableStatus& s = status();
        if (done(s)) return Status::ok();
        if (s.faulted()) return Status(StatusCode::kBadState, std::string("turntable: ") + s.fault_text());
        if (bus_.now_us() >= deadline)
            return Status(StatusCode::kTimeout, std::string("turntable: timed out waiting for ") +
                                                    std::string(what) + " (phase " + to_string(s.phase) +
                                                    ", activity " + to_string(s.activity) + ")");
    }
}

Status Turntable::enable() { return after(master_.enable(bus_.now_us())); }
Status Turntable::disable() { return after(master_.disable(bus_.now_us())); }
Status Turntable::spin(double deg_per_s) { return after(master_.spin(bus_.now_us(), deg_per_s)); }
Status Turntable::move_to(double deg) { return after(master_.move_to(bus_.now_us(), deg)); }
Status Turntable::home() { return after(master_.home(bus_.now_us())); }
Status Turntable::stop() { return after(master_.stop(bus_.now_us())); }
Status Turntable::quick_stop() { return after(master_.quick_stop(bus_.now_us())); }
Status Turntable::fault_reset() { return after(master_.fault_reset(bus_.now_us())); }

}  // namespace emask::drivers
