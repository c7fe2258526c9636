// Turntable: the CiA 402 turntable master (turntable_master.hpp) connected
// to a CanBus by a thin loop. No thread inside: the owner calls service() or
// poll() from its own loop (the firmware's poll loop, the emask-hw tool, a
// test stepping simulated time).
//
//   auto bus = open_can_bus("socketcan:can0", "bus.can");
//   auto table = Turntable::create(**bus, config);
//   (*table)->start();  (*table)->enable();
//   while (running) (*table)->poll(timeout_us);     // or service() on your schedule
//   AngleAt a = (*table)->angle_at(frame_mid_exposure_us);
//
// Angle timestamps: the drive samples its position at SYNC, so each sample
// is stamped with that SYNC's time on the bus clock (the controller's TX
// echo when the backend delivers own frames, else our send time). The
// TPDO's own receive time is later by the drive's response time plus the
// wait for the bus, neither constant; at 30 deg/s every 100 µs of that is
// 0.003 deg. SampleTimestamp::kReceive exists for drives that sample at
// transmission rather than at SYNC.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string_view>

#include "emask/drivers/can_bus.hpp"
#include "emask/drivers/turntable_master.hpp"

namespace emask::drivers {

class Turntable {
public:
    // A master for one drive on `bus` (not owned; it must outlive the
    // Turntable). Errors: kInvalidArgument from validate(config, config_key).
    static Expected<std::unique_ptr<Turntable>> create(CanBus& bus, const TurntableConfig& config,
                                                       std::string_view config_key = "turntable");

    // Sets the bus filters (exact ids of the drive's frames, plus SYNC for
    // our own echo) and begins bring-up. Errors: the bus's set_filters errors.
    Status start();

    // Reads every frame already received, runs the timers, sends what the
    // master emitted. Never waits. Errors: the first send or receive failure
    // (already handed to the master, which decides whether it is a fault).
    Status service();

    // Waits until the bus has a frame or the master's next deadline, at most
    // timeout_us, then service(). A bus without an fd (the memory bus) does
    // not wait. Errors: as service(), kIo if waiting fails.
    Status poll(std::int64_t timeout_us);

    // poll() until `done(status())` holds. Errors: kTimeout after timeout_us
    // (bus clock) naming `what`; kBadState when the master faults first
    // (its message); kUnsupported on a bus without an fd (simulated time
    // does not advance by waiting).
    Status run_until(const std::function<bool(const TurntableStatus&)>& done, std::int64_t timeout_us,
                     std::string_view what);

    // Commands (see TurntableMaster); frames go out at once.
    Status enable();
    Status disable();
    Status spin(double deg_per_s);
    Status move_to(double deg);
    Status home();
    Status stop();
    Status quick_stop();
    Status fault_reset();

    const TurntableStatus& status() const noexcept { return master_.status(); }
    AngleAt angle_at(MonotonicUs timestamp_us) const noexcept { return master_.angle_at(timestamp_us); }
    TurntableMaster& master() noexcept { return master_; }
    const TurntableMaster& master() const noexcept { return master_; }
    CanBus& bus() noexcept { return bus_; }

private:
    Turntable(CanBus& bus, const TurntableConfig& config) : bus_(bus), master_(config) {}
    Status flush();
    Status after(Status command);

    CanBus& bus_;
    TurntableMaster master_;
};

}  // namespace emask::drivers
