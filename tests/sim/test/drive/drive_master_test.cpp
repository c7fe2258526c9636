// The firmware's real CiA 402 master (drivers TurntableMaster / Turntable)
// against the virtual drive on the in-memory CAN bus, on simulated time:
// bring-up with drive_setup_writes, enable, homing on the switch (method
// 19), a spin at one turn per 10 s with the master's interpolated angle
// checked against the world's truth, stop, fault + reset, heartbeat loss.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <numbers>

#include "emask/drivers/can_bus_memory.hpp"
#include "emask/drivers/turntable.hpp"
#include "emask/sim/virtual_drive.hpp"

namespace emask::sim {
namespace {

constexpr protocol::canopen::cia402::PowerState ds_fault() {
    return protocol::canopen::cia402::PowerState::kFault;
}

using drivers::TurntableActivity;
using drivers::TurntableFault;
using drivers::TurntablePhase;

constexpr double kCountsPerDeg = static_cast<double>(1U << 20) / 360.0;

// The VirtualDrive as a node of a MemoryCanNetwork: what the bus hub does
// in emask-sim (every frame to on_frame with its bus time, then tick).
class DriveOnMemoryBus {
public:
    DriveOnMemoryBus(drivers::MemoryCanNetwork& net, VirtualDrive& drive)
        : bus_(net.attach("drive")), drive_(drive) {
        drive_.attach([this](const CanFrame& f) {
            if (!bus_->send(f)) ++send_failures;
        });
    }
    void service() {
        for (;;) {
            auto rx = bus_->receive(0);
            if (!rx) break;
            if (!rx->is_error()) drive_.on_frame(rx->frame, rx->timestamp_us);
        }
        drive_.tick(bus_->now_us());
    }
    int send_failures = 0;

private:
    std::unique_ptr<drivers::MemoryCanBus> bus_;
    VirtualDrive& drive_;
};

drivers::TurntableConfig master_config() {
    drivers::TurntableConfig c;
    c.node_id = 1;
    c.master_node_id = 127;
    c.sync_period_us = 10'000;
    c.acceleration_deg_per_s2 = 180;
    c.profile_velocity_deg_per_s = 90;
    c.max_velocity_deg_per_s = 120;
    c.homing_method = 19;
    c.homing_speed_deg_per_s = 10;
    c.homing_zero_speed_deg_per_s = 2;
    return c;
}

struct Rig {
    Rig() : world(42), net(1'000'000), master_bus(net.attach("master")) {
        VirtualDriveOptions o;  // default physics: 1 % ripple, stutter 0.2/s
        o.initial_angle_deg = 20;
        o.home_switch_start_deg = 90;
        auto d = VirtualDrive::create(world, o);
        EXPECT_TRUE(d.has_value());
        drive = std::move(d).value();
        node = std::make_unique<DriveOnMemoryBus>(net, *drive);
        net.set_logging(false);
        net.set_latency_us(130);  // an 8-byte frame at 1 Mbit/s
        auto t = drivers::Turntable::create(*master_bus, master_config());
        EXPECT_TRUE(t.has_value()) << (t ? "" : t.status().message());
        table = std::move(t).value();
    }
    const drivers::TurntableStatus& st() const { return table->status(); }
    void step() {
        net.advance_us(100);
        node->service();
        (void)table->service();
    }
    bool run_until(const std::function<bool()>& done, drivers::MonotonicUs max_us) {
        const drivers::MonotonicUs end = net.now_us() + max_us;
        while (net.now_us() < end) {
            step();
            if (done()) return true;
        }
        return false;
    }
    void run_for(drivers::MonotonicUs us) {
        const drivers::MonotonicUs end = net.now_us() + us;
        while (net.now_us() < end) step();
    }
    bool up_and_enabled() {
        if (!table->start()) return false;
        if (!run_until([&] { return st().phase == TurntablePhase::kRunning; }, 3'000'000)) return false;
        if (!table->enable()) return false;
        return run_until([&] { return st().enabled && st().activity == TurntableActivity::kIdle; },
                         2'000'000);
    }

    World world;
    drivers::MemoryCanNetwork net;
    std::unique_ptr<drivers::MemoryCanBus> master_bus;
    std::unique_ptr<VirtualDrive> drive;
    std::unique_ptr<DriveOnMemoryBus> node;
    std::unique_ptr<drivers::Turntable> table;
};

TEST(VirtualDriveWithMaster, BringUpHomeSpinStopAndAngleAccuracy) {
    Rig r;
    ASSERT_TRUE(r.up_and_enabled()) << r.st().fault_text();
    EXPECT_EQ(r.st().device_type, 0x00020192U);
    ASSERT_TRUE(r.st().supported_modes.has_value());
    EXPECT_EQ(*r.st().supported_modes, 0x25U);

    ASSERT_TRUE(r.table->home());
    ASSERT_TRUE(r.run_until([&] { return r.st().homed || r.st().faulted(); }, 20'000'000))
        << r.st().fault_text();
    ASSERT_FALSE(r.st().faulted()) << r.st().fault_text();
    EXPECT_DOUBLE_EQ(r.drive->encoder_offset_counts(), 90 * kCountsPerDeg);
    r.run_for(100'000);
    EXPECT_GT(r.st().position_deg, -0.05);  // stopped just past the edge it homed on
    EXPECT_LT(r.st().position_deg, 0.0);

    ASSERT_TRUE(r.table->spin(36.0)) << r.st().fault_text();  // one turn per 10 s
    r.run_for(1'000'000);
    ASSERT_EQ(r.st().activity, TurntableActivity::kSpinning) << r.st().fault_text();
    const double offset_deg = r.drive->encoder_offset_counts() / kCountsPerDeg;
    const double start_deg = r.world.turntable.latest().angle_rad * 180.0 / std::numbers::pi;
    double err_min = 1e9, err_max = -1e9;
    int checked = 0;
    const drivers::MonotonicUs end = r.net.now_us() + 3'000'000;
    while (r.net.now_us() < end) {
        r.run_for(1'000);
        const drivers::MonotonicUs t = r.net.now_us() - 15'000;  // between samples, inside the history
        const auto a = r.table->angle_at(t);
        ASSERT_TRUE(a.ok());
        const double truth_deg = r.world.turntable.angle_at_rad(t) * 180.0 / std::numbers::pi - offset_deg;
        err_min = std::min(err_min, a.angle_deg - truth_deg);
        err_max = std::max(err_max, a.angle_deg - truth_deg);
        ++checked;
    }
    const double travelled = r.world.turntable.latest().angle_rad * 180.0 / std::numbers::pi - start_deg;
    EXPECT_GT(travelled, 106.0);  // 3 s at 36 deg/s, less what ripple and stutter cost
    EXPECT_LT(travelled, 110.0);
    EXPECT_GE(checked, 2990);
    // Linear interpolation between 10 ms samples of a table with ripple and
    // stutter, 1-count quantisation, SYNC stamps vs the drive's sampling.
    EXPECT_GT(err_min, -0.01) << "max " << err_max;
    EXPECT_LT(err_max, 0.01) << "min " << err_min;
    std::printf("angle error vs truth: min %.5f deg, max %.5f deg over %d queries\n", err_min, err_max,
                checked);

    ASSERT_TRUE(r.table->stop());
    ASSERT_TRUE(r.run_until([&] { return r.st().activity == TurntableActivity::kIdle; }, 2'000'000));
    r.run_for(200'000);
    EXPECT_LT(std::fabs(r.drive->velocity_deg_per_s()), 0.2);
    EXPECT_FALSE(r.st().faulted()) << r.st().fault_text();
    EXPECT_EQ(r.node->send_failures, 0);
}

TEST(VirtualDriveWithMaster, InjectedFaultIsReportedAndReset) {
    Rig r;
    ASSERT_TRUE(r.up_and_enabled()) << r.st().fault_text();
    ASSERT_TRUE(r.table->spin(36.0));
    r.run_for(500'000);
    r.world.faults.drive_fault_code = 0x2310;
    r.world.faults.drive_fault_serial += 1;
    ASSERT_TRUE(r.run_until([&] { return r.st().faulted(); }, 100'000));
    EXPECT_EQ(r.st().fault, TurntableFault::kEmergency);
    EXPECT_EQ(r.st().emcy_code, 0x2310);
    ASSERT_TRUE(r.run_until([&] { return r.drive->power_state() == ds_fault(); }, 1'000'000));
    ASSERT_TRUE(r.table->fault_reset());
    ASSERT_TRUE(r.run_until([&] { return r.st().activity == TurntableActivity::kIdle; }, 2'000'000))
        << r.st().fault_text();
    EXPECT_FALSE(r.st().faulted()) << r.st().fault_text();
    EXPECT_EQ(r.drive->power_state(), protocol::canopen::cia402::PowerState::kSwitchOnDisabled);
    ASSERT_TRUE(r.table->enable());
    ASSERT_TRUE(
        r.run_until([&] { return r.st().enabled && r.st().activity == TurntableActivity::kIdle; }, 2'000'000))
        << r.st().fault_text();
}

TEST(VirtualDriveWithMaster, HeartbeatLossIsDetectedByBothSides) {
    Rig r;
    ASSERT_TRUE(r.up_and_enabled()) << r.st().fault_text();
    r.run_for(250'000);
    const drivers::MonotonicUs t_stop = r.net.now_us();
    r.world.faults.drive_heartbeat_stop = true;
    ASSERT_TRUE(r.run_until([&] { return r.st().faulted(); }, 1'000'000));
    EXPECT_EQ(r.st().fault, TurntableFault::kHeartbeatLost) << r.st().fault_text();
    const drivers::MonotonicUs detected = r.net.now_us() - t_stop;
    // The last heartbeat came up to one period (100 ms) before the stop; the
    // master's consumer allows 300 ms.
    EXPECT_GE(detected, 200'000U);
    EXPECT_LE(detected, 301'000U);
    // The master fell silent too: the drive's consumer (0x1016:1 = 300 ms)
    // times out, faults it (0x6007 = 1) and drops it to pre-operational.
    ASSERT_TRUE(r.run_until([&] { return r.drive->power_state() == ds_fault(); }, 1'000'000));
    EXPECT_EQ(r.drive->last_error_code(), 0x8130);
    EXPECT_EQ(r.drive->nmt_state(), protocol::canopen::NmtState::kPreOperational);
}

}  // namespace
}  // namespace emask::sim
