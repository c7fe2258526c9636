// LightWorker: the light-controller thread of emaskd (docs/firmware-light-worker.md).
//
// drivers::LightController blocks for up to ~660 ms per call when the
// controller does not answer, so it must never run on the control loop,
// which reacts to the e-stop within 20 ms. This worker owns the controller on
// its own thread: it brings it up (retrying), feeds its watchdog, polls its
// temperatures and fault bits, recovers it after Modbus timeouts, and
// carries out the control loop's requests. The control loop only talks to it
// through calls that never wait for I/O, an event queue with a pollable fd,
// and a health snapshot.
//
// The e-stop's fast light cut is the GPIO light_enable line (the control
// loop's job); all_off() here is the second, Modbus-level one.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "daemon/common/bounded_queue.hpp"
#include "daemon/light/light_health.hpp"
#include "daemon/light/light_requests.hpp"
#include "emask/drivers/clock.hpp"
#include "emask/drivers/light_controller.hpp"
#include "emask/drivers/status.hpp"
#include "emask/firmware/board_config.hpp"
#include "emask/protocol/modbus/light_channel.hpp"
#include "emask/protocol/modbus/light_state.hpp"

namespace emask::firmware::daemon {

struct LightEvent {
    enum class Kind : std::uint8_t { kHealthChanged, kRequestDone };
    Kind kind = Kind::kHealthChanged;
    std::uint64_t ticket = 0;  // kRequestDone: the request's ticket
    drivers::StatusCode code = drivers::StatusCode::kOk;
    std::string message;  // failure text
    LightHealth health;   // kHealthChanged: the new health
};

struct LightWorkerOptions {
    // status() poll: temperatures and fault bits.
    std::chrono::milliseconds status_period{200};
    // While comms_fault: retry reset_fault() / the start-up this often.
    std::chrono::milliseconds reconnect_period{1000};
    // Queued apply() requests, >= 1 (all_off() needs no slot).
    std::size_t request_queue = 16;
    // Events not yet popped; more are dropped and counted (events_dropped()).
    std::size_t event_queue = 64;
};

class LightWorker {
public:
    // Starts the thread, which opens config.url and starts the controller
    // with config.options / config.light (retrying every reconnect_period
    // until it answers; after a failed attempt health().comms_fault = true
    // with the reason). Returns at once; never fails.
    static std::unique_ptr<LightWorker> start(const BoardModbusConfig& config,
                                              LightWorkerOptions options = {});

    // All channels off (best effort), then stop and join.
    ~LightWorker();
    LightWorker(const LightWorker&) = delete;
    LightWorker& operator=(const LightWorker&) = delete;

    // Control thread, never waiting; each returns the request's ticket (its
    // kRequestDone event follows), nullopt if the queue is full.
    // While comms_fault, apply() fails fast: its kRequestDone (kBadState,
    // the fault reason) is posted at once, without going to the thread.
    std::optional<std::uint64_t> apply(protocol::modbus::LightChannel channel,
                                       const protocol::modbus::ChannelSettings& settings);
    // Safety: discards queued applies first (each gets kRequestDone
    // kBadState "discarded by all_off"), jumps the queue; never refused.
    std::optional<std::uint64_t> all_off();

    int event_fd() const noexcept;  // readable while events are queued
    bool pop_event(LightEvent& out);
    LightHealth health() const;  // latest snapshot

    // Events refused because the event queue was full (the control loop is
    // not popping): health() still has the latest state.
    std::uint64_t events_dropped() const noexcept;
    const std::string& url() const noexcept { return url_; }

private:
    LightWorker(const BoardModbusConfig& config, LightWorkerOptions options);

    // The worker thread: waits for requests until the next timed job is due.
    void run();
    drivers::MonotonicUs next_due_us() const noexcept;
    void run_due_jobs(drivers::MonotonicUs now_us);
    // One attempt to open the link and start the controller, or to
    // reset_fault() the existing one.
    void try_connect(drivers::MonotonicUs now_us);
    void poll_status(drivers::MonotonicUs now_us);
    void service(drivers::MonotonicUs now_us);
    void handle(const LightRequest& request);
    void switch_off_on_exit();
    // After every controller call: a fault the driver latched becomes comms_fault.
    void note_latch();
    void set_comms_fault(const std::string& why);
    // Copies working_ to the snapshot; posts kHealthChanged when its condition changed.
    void publish();
    void post(const LightEvent& event);
    void post_done(std::uint64_t ticket, const drivers::Status& status);
    // `message` as a reason line that names the URL.
    std::string describe_failure(const std::string& message) const;

    const std::string url_;
    const BoardModbusConfig config_;
    const LightWorkerOptions options_;

    LightRequestQueue requests_;
    BoundedQueue<LightEvent> events_;
    std::atomic<std::uint64_t> next_ticket_{1};
    std::atomic<std::uint64_t> events_dropped_{0};
    std::atomic<bool> comms_fault_{false};  // mirrors health_.comms_fault for apply()'s fast path
    std::atomic<bool> stopping_{false};

    mutable std::mutex health_mutex_;
    LightHealth health_;  // the published snapshot, guarded by health_mutex_

    // Worker thread only.
    std::unique_ptr<drivers::LightController> controller_;
    LightHealth working_;   // the worker's health, published on every change
    LightRequest request_;  // reused, so popping does not allocate
    drivers::MonotonicUs next_status_us_ = 0;
    drivers::MonotonicUs next_service_us_ = 0;
    drivers::MonotonicUs next_connect_us_ = 0;

    std::thread thread_;  // last: started after every member above exists
};

}  // namespace emask::firmware::daemon
