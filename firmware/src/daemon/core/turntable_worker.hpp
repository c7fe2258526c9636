// TurntableWorker: the CAN bus and the CiA 402 turntable master on a thread
// of their own.
//
// The master produces SYNC every 10 ms and watches the drive's TPDOs and
// heartbeat with deadlines of tens of milliseconds; the drive watches our
// heartbeat the same way. Those deadlines must hold while the control loop
// does something slow — configuring a camera (100+ ms on some drivers),
// detecting spots on a full frame — so the bus is serviced here, not in the
// control loop.
//
// Sharing: one mutex around the Turntable. Commands (spin, quick_stop, ...)
// take it and send their frames at once from the caller's thread, so an
// e-stop's quick stop is on the bus as soon as the control loop sees the
// edge. status() copies the status out; angle_at() interpolates under the
// lock (a few microseconds), so the slit-scan path reads the same history the
// bus thread writes.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <string_view>
#include <thread>

#include "emask/drivers/can_bus.hpp"
#include "emask/drivers/turntable.hpp"
#include "emask/drivers/unique_fd.hpp"

namespace emask::firmware::daemon {

class TurntableWorker {
public:
    // Creates the master on `bus` (taken over), sets the filters and begins
    // bring-up; the thread starts servicing at once. Errors: as
    // drivers::Turntable::create and start().
    static drivers::Expected<std::unique_ptr<TurntableWorker>> start(std::unique_ptr<drivers::CanBus> bus,
                                                                     const drivers::TurntableConfig& config,
                                                                     std::string_view config_key);
    ~TurntableWorker();  // stops the thread; the caller stops the table first
    TurntableWorker(const TurntableWorker&) = delete;
    TurntableWorker& operator=(const TurntableWorker&) = delete;

    drivers::Status enable();
    drivers::Status spin(double deg_per_s);
    drivers::Status move_to(double deg);  // profile position, unwrapped table degrees
    drivers::Status home();
    drivers::Status stop();
    drivers::Status quick_stop();
    drivers::Status fault_reset();

    drivers::TurntableStatus status() const;
    drivers::AngleAt angle_at(drivers::MonotonicUs timestamp_us) const;
    const drivers::TurntableConfig& config() const noexcept { return config_; }
    const std::string& url() const noexcept { return bus_->url(); }

    // The last service() error (the master has already judged it), for logs.
    std::string take_bus_error();

private:
    TurntableWorker(std::unique_ptr<drivers::CanBus> bus, const drivers::TurntableConfig& config);
    void run();
    template <typename Command>
    drivers::Status command(Command&& c);

    drivers::TurntableConfig config_;
    std::unique_ptr<drivers::CanBus> bus_;
    std::unique_ptr<drivers::Turntable> table_;
    mutable std::mutex mutex_;
    drivers::UniqueFd wake_;
    std::atomic<bool> stopping_{false};
    std::string bus_error_;  // guarded by mutex_
    bool bus_error_new_ = false;
    std::thread thread_;
};

}  // namespace emask::firmware::daemon
