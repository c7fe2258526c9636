#include "daemon/light/light_worker.hpp"

#include <algorithm>
#include <utility>

#include "daemon/common/log.hpp"
#include "emask/drivers/modbus_link.hpp"

namespace emask::firmware::daemon {

namespace pm = protocol::modbus;
using drivers::monotonic_now_us;
using drivers::MonotonicUs;
using drivers::Status;
using drivers::StatusCode;

namespace {

MonotonicUs to_us(std::chrono::milliseconds ms) noexcept {
    return static_cast<MonotonicUs>(std::max<std::chrono::milliseconds::rep>(1, ms.count())) * 1000U;
}

LightWorkerOptions checked(LightWorkerOptions o) noexcept {
    o.status_period = std::max(o.status_period, std::chrono::milliseconds(1));
    o.reconnect_period = std::max(o.reconnect_period, std::chrono::milliseconds(1));
    o.request_queue = std::max<std::size_t>(o.request_queue, 1);
    o.event_queue = std::max<std::size_t>(o.event_queue, 1);
    return o;
}

}  // namespace

std::unique_ptr<LightWorker> LightWorker::start(const BoardModbusConfig& config, LightWorkerOptions options) {
    std::unique_ptr<LightWorker> worker(new LightWorker(config, options));
    worker->thread_ = std::thread([w = worker.get()] { w->run(); });
    return worker;
}

LightWorker::LightWorker(const BoardModbusConfig& config, LightWorkerOptions options)
    : url_(config.url),
      config_(config),
      options_(checked(options)),
      requests_(options_.request_queue),
      events_(options_.event_queue) {
    // Not yet a comms fault: the first attempt runs as soon as the thread
    // does, and a fault bit raised for the few ms a connect takes would stay
    // latched until the host clears it. healthy() is false until it answers.
    working_.reason = "light controller on " + url_ + ": connecting";
    health_ = working_;
}

LightWorker::~LightWorker() {
    stopping_ = true;
    requests_.close();
    if (thread_.joinable()) thread_.join();
}

// ------------------------------------------------------------ control thread

std::optional<std::uint64_t> LightWorker::apply(pm::LightChannel channel,
                                                const pm::ChannelSettings& settings) {
    const std::uint64_t ticket = next_ticket_.fetch_add(1);
    if (comms_fault_.load()) {
        // Fail fast: the worker may be inside a reconnect attempt that takes
        // the controller's full timeout; the control loop should not wait
        // for it to learn that the light is unreachable.
        LightEvent done;
        done.kind = LightEvent::Kind::kRequestDone;
        done.ticket = ticket;
        done.code = StatusCode::kBadState;
        done.message = health().reason;
        if (!events_.try_push(done)) {
            ++events_dropped_;
            return std::nullopt;
        }
        return ticket;
    }
    if (!requests_.push_apply(ticket, channel, settings)) return std::nullopt;
    return ticket;
}

std::optional<std::uint64_t> LightWorker::all_off() {
    const std::uint64_t ticket = next_ticket_.fetch_add(1);
    requests_.push_all_off(ticket);
    return ticket;
}

int LightWorker::event_fd() const noexcept { return events_.wait_fd(); }

bool LightWorker::pop_event(LightEvent& out) { return events_.try_pop(out); }

LightHealth LightWorker::health() const {
    std::lock_guard<std::mutex> lock(health_mutex_);
    return health_;
}

std::uint64_t LightWorker::events_dropped() const noexcept { return events_dropped_.load(); }

// ------------------------------------------------------------- worker thread

void LightWorker::run() {
    try_connect(monotonic_now_us());
    while (!stopping_) {
        const MonotonicUs now = monotonic_now_us();
        const MonotonicUs due = next_due_us();
        const auto wait = std::chrono::microseconds(due > now ? due - now : 0);
        if (requests_.pop_for(request_, wait)) handle(request_);
        if (stopping_) break;
        run_due_jobs(monotonic_now_us());
    }
    switch_off_on_exit();
}

MonotonicUs LightWorker::next_due_us() const noexcept {
    if (working_.comms_fault || !controller_) return next_connect_us_;
    return std::min(next_service_us_, next_status_us_);
}

void LightWorker::run_due_jobs(MonotonicUs now_us) {
    if (working_.comms_fault || !controller_) {
        if (now_us >= next_connect_us_) try_connect(now_us);
        return;
    }
    // The watchdog feed first: a late status poll costs nothing, a late feed
    // switches the lights off.
    if (now_us >= next_service_us_) service(now_us);
    if (!working_.comms_fault && now_us >= next_status_us_) poll_status(monotonic_now_us());
}

void LightWorker::try_connect(MonotonicUs now_us) {
    next_connect_us_ = now_us + to_us(options_.reconnect_period);
    Status st;
    if (controller_) {
        st = controller_->reset_fault();
    } else {
        const std::string what = config_.link.what.empty() ? "modbus.link" : config_.link.what;
        auto link = drivers::open_modbus_link(url_, what, config_.options);
        if (!link) {
            st = link.status();
        } else {
            auto lc = drivers::LightController::start(std::move(*link), config_.light);
            if (lc) {
                controller_ = std::move(*lc);
            } else {
                st = lc.status();
            }
        }
    }
    if (!st) {
        set_comms_fault(st.message());
        return;
    }
    log_notice("light-connected", {{"url", url_}});
    working_.comms_fault = false;
    next_service_us_ = now_us;
    // A fresh reading right away, so the first health after (re)connecting
    // already says whether the controller itself is well.
    poll_status(monotonic_now_us());
}

void LightWorker::poll_status(MonotonicUs now_us) {
    next_status_us_ = now_us + to_us(options_.status_period);
    auto st = controller_->status();
    if (st) {
        take_status(working_, *st, url_, now_us);
    } else if (controller_->link().last_error().kind == drivers::ModbusErrorKind::kNone) {
        // The exchange worked but the reading is invalid (e.g. a broken
        // temperature sensor): the controller answers, but cannot be trusted
        // to protect its LEDs.
        working_.connected = true;
        working_.controller_fault = true;
        working_.reason = describe_failure(st.status().message());
        working_.comms = controller_->counters();
        working_.updated_us = now_us;
    } else {
        working_.connected = false;
        working_.reason = describe_failure(st.status().message());
        working_.comms = controller_->counters();
        working_.updated_us = now_us;
    }
    note_latch();
    if (!working_.comms_fault) publish();
}

void LightWorker::service(MonotonicUs now_us) {
    const auto& lo = controller_->options();
    const bool feeding = lo.manage_watchdog && lo.watchdog_timeout_ms != 0;
    // At least twice per feed period, so a feed is never more than half a
    // period late however the status polls and requests fall.
    const MonotonicUs period_us =
        feeding ? std::max<MonotonicUs>(1000, static_cast<MonotonicUs>(controller_->feed_period_ms()) * 500U)
                : to_us(options_.status_period);
    next_service_us_ = now_us + period_us;
    if (Status st = controller_->service(now_us); !st) {
        log_debug("light-service-failed", {{"url", url_}, {"error", st.message()}});
    }
    note_latch();
}

void LightWorker::handle(const LightRequest& request) {
    if (request.kind == LightRequest::Kind::kApply) {
        if (working_.comms_fault || !controller_) {
            post_done(request.ticket, Status(StatusCode::kBadState, working_.reason));
            return;
        }
        Status st = controller_->set_channel(request.channel, request.settings);
        note_latch();
        post_done(request.ticket, st);
        return;
    }
    for (const std::uint64_t t : request.discarded) {
        post_done(
            t, Status(StatusCode::kBadState, "light controller on " + url_ + ": apply discarded by all_off"));
    }
    Status st = (working_.comms_fault || !controller_) ? Status(StatusCode::kBadState, working_.reason)
                                                       : controller_->all_off();
    note_latch();
    if (!st) log_warning("light-all-off-failed", {{"url", url_}, {"error", st.message()}});
    for (const std::uint64_t t : request.all_off_tickets) post_done(t, st);
}

void LightWorker::switch_off_on_exit() {
    // With a fault latched the driver refuses writes and no longer feeds the
    // watchdog, so the controller switches the lights off by itself.
    if (!controller_ || controller_->fault()) return;
    if (Status st = controller_->all_off(); !st) {
        log_warning("light-all-off-failed", {{"url", url_}, {"error", st.message()}, {"when", "stopping"}});
    }
}

void LightWorker::note_latch() {
    if (working_.comms_fault || !controller_ || !controller_->fault()) return;
    set_comms_fault(controller_->fault()->reason);
}

void LightWorker::set_comms_fault(const std::string& why) {
    working_.comms_fault = true;
    working_.connected = false;
    working_.reason = describe_failure(why);
    if (controller_) working_.comms = controller_->counters();
    working_.updated_us = monotonic_now_us();
    publish();
}

void LightWorker::publish() {
    bool changed = false;
    {
        std::lock_guard<std::mutex> lock(health_mutex_);
        changed = !same_condition(health_, working_);
        health_ = working_;
    }
    comms_fault_ = working_.comms_fault;
    if (!changed) return;
    const std::initializer_list<LogField> fields = {{"url", url_},
                                                    {"healthy", working_.healthy()},
                                                    {"connected", working_.connected},
                                                    {"overtemp", working_.overtemp},
                                                    {"controller_fault", working_.controller_fault},
                                                    {"comms_fault", working_.comms_fault},
                                                    {"reason", working_.reason}};
    log_event(working_.healthy() ? LogLevel::kNotice : LogLevel::kWarning, "light-health", fields);
    LightEvent event;
    event.kind = LightEvent::Kind::kHealthChanged;
    event.health = working_;
    post(event);
}

void LightWorker::post(const LightEvent& event) {
    if (!events_.try_push(event)) ++events_dropped_;
}

void LightWorker::post_done(std::uint64_t ticket, const Status& status) {
    LightEvent done;
    done.kind = LightEvent::Kind::kRequestDone;
    done.ticket = ticket;
    done.code = status.code();
    done.message = status.message();
    post(done);
}

std::string LightWorker::describe_failure(const std::string& message) const {
    if (message.find(url_) != std::string::npos) return message;
    return "light controller on " + url_ + ": " + message;
}

}  // namespace emask::firmware::daemon
