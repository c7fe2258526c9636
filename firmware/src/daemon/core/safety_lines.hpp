// SafetyLines: the board's GPIO lines, owned by a thread that watches the
// e-stop input and reacts to it on its own.
//
// The e-stop reaction must not wait for the control loop, whose turns can be
// long now and then (a camera being configured takes 100+ ms on some
// drivers; spot detection on a full frame some milliseconds). So this thread
// polls the GPIO edge events and, on an e-stop edge, at once drops the
// light-enable, strobe and projector lines and sends the CAN quick stop
// (TurntableWorker is thread-safe); then it hands the event to the control
// loop for the slower part (Modbus all-off, ending the session, the state).
//
// While the e-stop is pressed the outputs that power the lights cannot be
// raised again (set() refuses), so a control loop that has not yet seen the
// event cannot switch a light back on behind the reaction's back.
//
// drivers::Gpio is not thread-safe: every access goes through one mutex.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <thread>

#include "daemon/common/bounded_queue.hpp"
#include "daemon/core/turntable_worker.hpp"
#include "emask/drivers/gpio.hpp"

namespace emask::firmware::daemon {

struct SafetyEvent {
    drivers::GpioEvent gpio;              // the input edge (e-stop or start button)
    drivers::MonotonicUs reacted_us = 0;  // e-stop rising: when lights were cut and the quick stop sent
    std::int64_t reaction_us = -1;        // reacted_us - edge timestamp; -1 for other events
};

class SafetyLines {
public:
    // Takes the lines and starts the watcher. The e-stop's current level is
    // read first: pressed at start-up counts as an edge now.
    static drivers::Expected<std::unique_ptr<SafetyLines>> start(std::unique_ptr<drivers::Gpio> gpio,
                                                                 TurntableWorker& table);
    ~SafetyLines();
    SafetyLines(const SafetyLines&) = delete;
    SafetyLines& operator=(const SafetyLines&) = delete;

    bool has(drivers::GpioRole role) const noexcept { return gpio_->has(role); }
    // Errors: kBadState when raising a light output while the e-stop is
    // pressed; the Gpio's own errors.
    drivers::Status set(drivers::GpioRole role, bool active);
    drivers::Expected<bool> get(drivers::GpioRole role);
    bool estop_pressed() const noexcept { return estop_pressed_.load(); }

    // For the control loop: readable while events are queued.
    int event_fd() const noexcept { return events_.wait_fd(); }
    bool pop_event(SafetyEvent& out) { return events_.try_pop(out); }
    const drivers::Gpio& gpio() const noexcept { return *gpio_; }

private:
    SafetyLines(std::unique_ptr<drivers::Gpio> gpio, TurntableWorker& table);
    void run();
    void react(const drivers::GpioEvent& event);
    void cut_lights_locked();

    std::unique_ptr<drivers::Gpio> gpio_;
    TurntableWorker& table_;
    std::mutex mutex_;  // guards gpio_
    std::atomic<bool> estop_pressed_{false};
    std::atomic<bool> stopping_{false};
    BoundedQueue<SafetyEvent> events_{64};
    drivers::UniqueFd wake_;
    std::thread thread_;
};

}  // namespace emask::firmware::daemon
