// The firmware's real CiA 402 master against the virtual drive across the
// real simulator bus: Turntable on the simcan:PATH backend, the drive as an
// in-process node of CanHub, both in real time on CLOCK_MONOTONIC. This is
// the path emaskd takes on the simulated board, minus the process boundary.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "emask/drivers/can_bus.hpp"
#include "emask/drivers/turntable.hpp"
#include "emask/sim/can_hub.hpp"
#include "emask/sim/virtual_drive.hpp"

namespace emask::sim {
namespace {

using drivers::TurntableActivity;
using drivers::TurntablePhase;
using drivers::TurntableStatus;

constexpr double kCountsPerDeg = static_cast<double>(1U << 20) / 360.0;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

class DriveOverSimcan : public ::testing::Test {
protected:
    void SetUp() override {
        char tmpl[] = "/tmp/emask-simcan-drive-XXXXXX";
        ASSERT_NE(::mkdtemp(tmpl), nullptr);
        dir_ = tmpl;
        VirtualDriveOptions o;
        o.initial_angle_deg = 20;
        o.home_switch_start_deg = 60;
        auto d = VirtualDrive::create(world_, o);
        ASSERT_TRUE(d) << d.status().message();
        drive_ = std::shared_ptr<VirtualDrive>(std::move(*d));
        CanHubOptions h;
        h.path = dir_ + "/can.sock";
        auto hub = CanHub::start(world_, h, {drive_});
        ASSERT_TRUE(hub) << hub.status().message();
        hub_ = std::move(*hub);
        auto bus = drivers::open_can_bus("simcan:" + h.path, "can.bus");
        ASSERT_TRUE(bus) << bus.status().message();
        bus_ = std::move(*bus);
        drivers::TurntableConfig c;
        c.homing_method = 19;
        c.acceleration_deg_per_s2 = 90;
        c.homing_speed_deg_per_s = 40;       // 40 deg to the switch in about a second,
        c.homing_zero_speed_deg_per_s = 10;  // then back across the 5 deg cam
        auto table = drivers::Turntable::create(*bus_, c);
        ASSERT_TRUE(table) << table.status().message();
        table_ = std::move(*table);
        ASSERT_TRUE(table_->start());
    }
    void TearDown() override {
        table_.reset();
        bus_.reset();
        hub_.reset();
        std::filesystem::remove_all(dir_);
    }
    const TurntableStatus& st() const { return table_->status(); }
    drivers::Status until(const std::function<bool(const TurntableStatus&)>& done, std::int64_t timeout_us,
                          const char* what) {
        return table_->run_until(done, timeout_us, what);
    }
    void run_for_us(std::int64_t us) {
        (void)until([](const TurntableStatus&) { return false; }, us, "waiting");
    }

    World world_{11};
    std::string dir_;
    std::shared_ptr<VirtualDrive> drive_;
    std::unique_ptr<CanHub> hub_;
    std::unique_ptr<drivers::CanBus> bus_;
    std::unique_ptr<drivers::Turntable> table_;
};

TEST_F(DriveOverSimcan, BringUpHomeSpinAndTheMastersAngleMatchesTheTruth) {
    ASSERT_TRUE(until([](const TurntableStatus& s) { return s.phase == TurntablePhase::kRunning; }, 5'000'000,
                      "bring-up"))
        << st().fault_text();
    ASSERT_TRUE(table_->enable());
    ASSERT_TRUE(until([](const TurntableStatus& s) { return s.enabled; }, 2'000'000, "enable"));
    ASSERT_TRUE(table_->home());
    ASSERT_TRUE(until([](const TurntableStatus& s) { return s.homed; }, 10'000'000, "homing"))
        << st().fault_text();
    // Homing on the switch edge at 60 deg: the drive's zero is there now.
    EXPECT_DOUBLE_EQ(drive_->encoder_offset_counts(), 60 * kCountsPerDeg);

    ASSERT_TRUE(table_->spin(36.0));
    run_for_us(1'000'000);  // past the ramp
    ASSERT_EQ(st().activity, TurntableActivity::kSpinning) << st().fault_text();
    const double offset_deg = drive_->encoder_offset_counts() / kCountsPerDeg;
    const double start_deg = world_.turntable.latest().angle_rad * kRadToDeg;
    double err_min = 1e9;
    double err_max = -1e9;
    int checked = 0;
    const auto end = drivers::monotonic_now_us() + 1'500'000;
    while (drivers::monotonic_now_us() < end) {
        run_for_us(5'000);
        // A time well inside the master's history: between two SYNC samples.
        const drivers::MonotonicUs t = drivers::monotonic_now_us() - 25'000;
        const auto a = table_->angle_at(t);
        ASSERT_TRUE(a.ok());
        const double truth_deg = world_.turntable.angle_at_rad(t) * kRadToDeg - offset_deg;
        err_min = std::min(err_min, a.angle_deg - truth_deg);
        err_max = std::max(err_max, a.angle_deg - truth_deg);
        ++checked;
    }
    const double travelled_deg = world_.turntable.latest().angle_rad * kRadToDeg - start_deg;
    // 1.5 s at 36 deg/s, give or take ripple, stutter and a loaded machine's timing.
    EXPECT_GT(travelled_deg, 48.0);
    EXPECT_LT(travelled_deg, 60.0);
    EXPECT_GT(checked, 50);
    // Real sockets and threads: the SYNC stamp is our send time, the drive
    // samples when the hub hands it the SYNC (tens to hundreds of µs later;
    // at 36 deg/s, 100 µs is 0.0036 deg). A loaded machine can add a few ms.
    EXPECT_GT(err_min, -0.05) << "max " << err_max;
    EXPECT_LT(err_max, 0.05) << "min " << err_min;
    std::printf("simcan angle error vs truth: min %.4f deg, max %.4f deg over %d queries\n", err_min, err_max,
                checked);

    ASSERT_TRUE(table_->stop());
    ASSERT_TRUE(until([](const TurntableStatus& s) { return s.activity == TurntableActivity::kIdle; },
                      3'000'000, "stop"));
    EXPECT_FALSE(st().faulted()) << st().fault_text();
    EXPECT_GT(hub_->stats().frames_delivered, 100U);
}

TEST_F(DriveOverSimcan, InjectedEmergencyReachesTheMasterAsAFault) {
    ASSERT_TRUE(until([](const TurntableStatus& s) { return s.phase == TurntablePhase::kRunning; }, 5'000'000,
                      "bring-up"));
    ASSERT_TRUE(table_->enable());
    ASSERT_TRUE(until([](const TurntableStatus& s) { return s.enabled; }, 2'000'000, "enable"));
    ASSERT_TRUE(apply_fault(world_, "drive.fault", std::vector<std::string>{"0x7500"}));
    const auto t0 = drivers::monotonic_now_us();
    (void)until([](const TurntableStatus& s) { return s.faulted(); }, 1'000'000, "fault");
    const auto dt_us = drivers::monotonic_now_us() - t0;
    ASSERT_TRUE(st().faulted());
    EXPECT_EQ(st().emcy_code, 0x7500);
    EXPECT_LT(dt_us, 200'000U);  // one drive tick plus a bus hop; generous for a loaded machine
}

}  // namespace
}  // namespace emask::sim
