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
// The same thread drives the STROBE line: the light controller fires one
// pulse on each rising edge, and the camera free-runs, so the next exposure
// is predicted from the frames seen so far (StrobeScheduler) and the line is
// raised from a timerfd just before it. On this thread the edge lands within
// tens of microseconds of its time whatever the control loop is doing; a
// late edge would leave a frame dark.
//
// drivers::Gpio is not thread-safe: every access goes through one mutex.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "daemon/common/bounded_queue.hpp"
#include "daemon/core/turntable_worker.hpp"
#include "daemon/state/strobe_timing.hpp"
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

    // Strobe: configure and start pulsing (nothing happens until two frames
    // have been seen), feed every delivered frame, stop (line low).
    void strobe_start(std::uint32_t frame_period_us, std::uint32_t exposure_us, std::uint32_t pulse_width_us);
    void strobe_frame(std::uint64_t sequence, drivers::MonotonicUs mid_exposure_us);
    void strobe_stop();
    std::uint64_t strobe_pulses() const noexcept { return strobe_pulses_.load(); }
    std::uint64_t strobe_late_edges() const noexcept { return strobe_late_.load(); }

    // For the control loop: readable while events are queued.
    int event_fd() const noexcept { return events_.wait_fd(); }
    bool pop_event(SafetyEvent& out) { return events_.try_pop(out); }
    const drivers::Gpio& gpio() const noexcept { return *gpio_; }

private:
    SafetyLines(std::unique_ptr<drivers::Gpio> gpio, TurntableWorker& table);
    void run();
    void react(const drivers::GpioEvent& event);
    void cut_lights_locked();
    void on_strobe_timer();
    void arm_locked(drivers::MonotonicUs at_us);
    void wake();

    std::unique_ptr<drivers::Gpio> gpio_;
    TurntableWorker& table_;
    std::mutex mutex_;  // guards gpio_
    std::atomic<bool> estop_pressed_{false};
    std::atomic<bool> stopping_{false};
    BoundedQueue<SafetyEvent> events_{64};
    drivers::UniqueFd wake_;
    drivers::UniqueFd strobe_timer_;
    // strobe state, guarded by mutex_
    StrobeScheduler strobe_;
    bool strobe_on_ = false;
    bool strobe_high_ = false;
    std::optional<StrobePulse> pulse_;
    std::atomic<std::uint64_t> strobe_pulses_{0};
    std::atomic<std::uint64_t> strobe_late_{0};  // rising edges set more than 200 us after their time
    std::thread thread_;
};

}  // namespace emask::firmware::daemon
