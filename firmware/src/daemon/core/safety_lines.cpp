#include "daemon/core/safety_lines.hpp"

#include <poll.h>
#include <sys/eventfd.h>
#include <sys/timerfd.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>

#include "daemon/common/log.hpp"

namespace emask::firmware::daemon {

using drivers::GpioRole;
using drivers::MonotonicUs;

namespace {

constexpr MonotonicUs kSecond = 1'000'000U;
constexpr MonotonicUs kLateEdgeUs = 200;

void arm_timer(int fd, MonotonicUs at_us) {
    itimerspec spec{};
    spec.it_value.tv_sec = static_cast<time_t>(at_us / kSecond);
    spec.it_value.tv_nsec = static_cast<long>((at_us % kSecond) * 1000U);
    if (spec.it_value.tv_sec == 0 && spec.it_value.tv_nsec == 0) spec.it_value.tv_nsec = 1;
    ::timerfd_settime(fd, TFD_TIMER_ABSTIME, &spec, nullptr);
}

void disarm_timer(int fd) {
    itimerspec spec{};
    ::timerfd_settime(fd, 0, &spec, nullptr);
}

bool powers_a_light(GpioRole role) {
    return role == GpioRole::kLightEnable || role == GpioRole::kStrobe || role == GpioRole::kProjectorEnable;
}

}  // namespace

SafetyLines::SafetyLines(std::unique_ptr<drivers::Gpio> gpio, TurntableWorker& table)
    : gpio_(std::move(gpio)),
      table_(table),
      wake_(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)),
      strobe_timer_(::timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC)) {}

drivers::Expected<std::unique_ptr<SafetyLines>> SafetyLines::start(std::unique_ptr<drivers::Gpio> gpio,
                                                                   TurntableWorker& table) {
    std::unique_ptr<SafetyLines> lines(new SafetyLines(std::move(gpio), table));
    if (!lines->wake_) return drivers::Status::from_errno(errno, "eventfd");
    if (!lines->strobe_timer_) return drivers::Status::from_errno(errno, "timerfd_create");
    {
        std::lock_guard<std::mutex> lock(lines->mutex_);
        lines->cut_lights_locked();
        auto level = lines->gpio_->get(GpioRole::kEstop);
        if (!level) return level.status();
        if (*level) {
            // Pressed before we started: react as to an edge now.
            drivers::GpioEvent e;
            e.role = GpioRole::kEstop;
            e.edge = drivers::GpioEdge::kRising;
            e.timestamp_us = drivers::monotonic_now_us();
            lines->estop_pressed_.store(true);
            (void)table.quick_stop();
            lines->events_.try_push(SafetyEvent{e, drivers::monotonic_now_us(), 0});
        }
    }
    lines->thread_ = std::thread([l = lines.get()] { l->run(); });
    return lines;
}

void SafetyLines::wake() {
    const std::uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = ::write(wake_.get(), &one, sizeof one);
}

SafetyLines::~SafetyLines() {
    stopping_.store(true);
    wake();
    if (thread_.joinable()) thread_.join();
    std::lock_guard<std::mutex> lock(mutex_);
    cut_lights_locked();
}

void SafetyLines::cut_lights_locked() {
    strobe_on_ = false;
    strobe_high_ = false;
    pulse_.reset();
    disarm_timer(strobe_timer_.get());
    for (GpioRole role : {GpioRole::kLightEnable, GpioRole::kStrobe, GpioRole::kProjectorEnable}) {
        if (!gpio_->has(role)) continue;
        if (drivers::Status s = gpio_->set(role, false); !s) {
            log_error("gpio", {{"line", drivers::to_string(role)}, {"error", s.message()}});
        }
    }
}

drivers::Status SafetyLines::set(GpioRole role, bool active) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (active && powers_a_light(role) && estop_pressed_.load()) {
        return {drivers::StatusCode::kBadState,
                std::string("gpio.") + drivers::to_string(role) + ": refused while the e-stop is pressed"};
    }
    return gpio_->set(role, active);
}

drivers::Expected<bool> SafetyLines::get(GpioRole role) {
    std::lock_guard<std::mutex> lock(mutex_);
    return gpio_->get(role);
}

void SafetyLines::run() {
    std::array<drivers::GpioEvent, 16> events{};
    while (!stopping_.load(std::memory_order_relaxed)) {
        int timeout_ms = 100;
        {
            std::lock_guard<std::mutex> lock(mutex_);
            if (auto deadline = gpio_->next_deadline_us()) {  // a debounced edge settles then
                const MonotonicUs now = drivers::monotonic_now_us();
                timeout_ms = *deadline <= now ? 0 : static_cast<int>((*deadline - now + 999) / 1000);
            }
        }
        std::array<pollfd, 3> fds{
            {{gpio_->event_fd(), POLLIN, 0}, {strobe_timer_.get(), POLLIN, 0}, {wake_.get(), POLLIN, 0}}};
        if (::poll(fds.data(), fds.size(), timeout_ms) < 0 && errno != EINTR) {
            log_error("gpio_poll", {{"error", std::strerror(errno)}});
            continue;
        }
        if (fds[2].revents & POLLIN) {
            std::uint64_t count = 0;
            [[maybe_unused]] const ssize_t r = ::read(wake_.get(), &count, sizeof count);
        }
        // Inputs first: an e-stop edge and a strobe edge due together, the
        // e-stop wins (and cuts the strobe).
        const bool strobe_due = (fds[1].revents & POLLIN) != 0;
        for (;;) {
            std::size_t n = 0;
            {
                std::lock_guard<std::mutex> lock(mutex_);
                auto got = gpio_->poll_events(events);
                if (!got) {
                    log_error("gpio", {{"error", got.status().message()}});
                    break;
                }
                n = *got;
            }
            for (std::size_t i = 0; i < n; ++i) react(events[i]);
            if (n < events.size()) break;
        }
        if (strobe_due) on_strobe_timer();
    }
}

void SafetyLines::arm_locked(MonotonicUs at_us) { arm_timer(strobe_timer_.get(), at_us); }

void SafetyLines::on_strobe_timer() {
    std::uint64_t expirations = 0;
    [[maybe_unused]] const ssize_t r = ::read(strobe_timer_.get(), &expirations, sizeof expirations);
    std::lock_guard<std::mutex> lock(mutex_);
    if (!strobe_on_ || !pulse_ || estop_pressed_.load()) return;
    const MonotonicUs now = drivers::monotonic_now_us();
    if (!strobe_high_) {
        if (now > pulse_->rise_us + kLateEdgeUs) strobe_late_.fetch_add(1);
        (void)gpio_->set(GpioRole::kStrobe, true);
        strobe_high_ = true;
        strobe_pulses_.fetch_add(1);
        arm_locked(std::max(pulse_->fall_us, now + 1));
    } else {
        (void)gpio_->set(GpioRole::kStrobe, false);
        strobe_high_ = false;
        pulse_ = strobe_.next_pulse(now);
        if (pulse_) arm_locked(pulse_->rise_us);
    }
}

void SafetyLines::strobe_start(std::uint32_t frame_period_us, std::uint32_t exposure_us,
                               std::uint32_t pulse_width_us) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!gpio_->has(GpioRole::kStrobe)) return;
    strobe_.configure(frame_period_us, exposure_us, pulse_width_us);
    strobe_.reset();
    strobe_on_ = true;
    strobe_high_ = false;
    pulse_.reset();
}

void SafetyLines::strobe_frame(std::uint64_t sequence, MonotonicUs mid_exposure_us) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!strobe_on_) return;
    strobe_.on_frame(sequence, mid_exposure_us);
    // Idle (no pulse planned): plan the next one now that the phase is known.
    if (!pulse_ && !strobe_high_) {
        pulse_ = strobe_.next_pulse(drivers::monotonic_now_us());
        if (pulse_) arm_locked(pulse_->rise_us);
    }
}

void SafetyLines::strobe_stop() {
    std::lock_guard<std::mutex> lock(mutex_);
    strobe_on_ = false;
    pulse_.reset();
    disarm_timer(strobe_timer_.get());
    if (strobe_high_ || gpio_->has(GpioRole::kStrobe)) (void)gpio_->set(GpioRole::kStrobe, false);
    strobe_high_ = false;
}

void SafetyLines::react(const drivers::GpioEvent& event) {
    SafetyEvent out{event, 0, -1};
    if (event.role == GpioRole::kEstop && event.edge == drivers::GpioEdge::kRising) {
        {
            std::lock_guard<std::mutex> lock(mutex_);
            estop_pressed_.store(true);
            cut_lights_locked();
        }
        (void)table_.quick_stop();
        out.reacted_us = drivers::monotonic_now_us();
        out.reaction_us =
            static_cast<std::int64_t>(out.reacted_us) - static_cast<std::int64_t>(event.timestamp_us);
    } else if (event.role == GpioRole::kEstop) {
        if (event.after_loss) {
            // An edge was lost: trust the level, not the edge kind.
            auto level = get(GpioRole::kEstop);
            if (level && *level) {
                drivers::GpioEvent pressed = event;
                pressed.edge = drivers::GpioEdge::kRising;
                return react(pressed);
            }
        }
        estop_pressed_.store(false);
    }
    if (!events_.try_push(out)) log_error("safety_event_dropped", {{"role", drivers::to_string(event.role)}});
}

}  // namespace emask::firmware::daemon
