// CiA 402 behaviour of the virtual drive over RPDO/TPDO: power state machine,
// quick stop, fault injection and reset, profile velocity, profile position
// handshake, homing on the switch, stall -> following error -> EMCY 0x8611,
// heartbeat consumer timeout.
#include <gtest/gtest.h>

#include <cmath>

#include "drive_test_support.hpp"
#include "emask/protocol/canopen/emcy.hpp"

namespace emask::sim::testing {
namespace {

using A = co::SdoAbortCode;
using P = ds::PowerState;

std::vector<co::Emcy> emcys(const DriveHarness& h) {
    std::vector<co::Emcy> out;
    for (const auto& s : h.frames_with_id(0x081))
        if (auto e = co::decode_emcy(s.frame); e.ok()) out.push_back(*e);
    return out;
}

TEST(VirtualDriveCia402, SynchronousRpdoTakesEffectAtTheNextSync) {
    DriveHarness h;
    h.bring_up_with_emask_mapping();
    h.rpdo1(0x06, 0);
    h.run_us(5'000);
    EXPECT_EQ(h.drive->power_state(), P::kSwitchOnDisabled);  // received, not applied yet
    h.sync();
    EXPECT_EQ(h.drive->power_state(), P::kReadyToSwitchOn);
    h.cycle(20'000, 0x07, 0, false);
    EXPECT_EQ(h.drive->power_state(), P::kSwitchedOn);
    h.cycle(20'000, 0x0F, 0, false);
    EXPECT_EQ(h.drive->power_state(), P::kOperationEnabled);
    EXPECT_EQ(h.drive->statusword() & 0x6F, 0x27);
    h.cycle(20'000, 0x07, 0, false);
    EXPECT_EQ(h.drive->power_state(), P::kSwitchedOn);
    h.cycle(20'000, 0x06, 0, false);
    EXPECT_EQ(h.drive->power_state(), P::kReadyToSwitchOn);
    h.cycle(20'000, 0x00, 0, false);
    EXPECT_EQ(h.drive->power_state(), P::kSwitchOnDisabled);
}

TEST(VirtualDriveCia402, QuickStopOptionsTwoAndSix) {
    DriveHarness h;
    h.bring_up_with_emask_mapping();
    ASSERT_EQ(h.sdo_write(0x6060, 0, 3, 1), A::kNone);
    h.enable();
    const auto v = static_cast<std::int32_t>(36 * counts_per_deg());
    h.cycle(1'000'000, 0x0F, v, false);
    EXPECT_NEAR(h.drive->velocity_deg_per_s(), 36, 0.5);
    h.cycle(20'000, 0x02, v, false);  // option 2 (default): ramp, then switch on disabled
    EXPECT_EQ(h.drive->power_state(), P::kQuickStopActive);
    h.cycle(500'000, 0x02, v, false);
    EXPECT_EQ(h.drive->power_state(), P::kSwitchOnDisabled);
    EXPECT_LT(std::fabs(h.drive->velocity_deg_per_s()), 0.2);

    ASSERT_EQ(h.sdo_write(0x605A, 0, 6, 2), A::kNone);
    h.enable();
    h.cycle(1'000'000, 0x0F, v, false);
    h.cycle(500'000, 0x02, v, false);
    EXPECT_EQ(h.drive->power_state(), P::kQuickStopActive);  // option 6 holds there
    EXPECT_LT(std::fabs(h.drive->velocity_deg_per_s()), 0.2);
    h.cycle(20'000, 0x0F, v, false);
    EXPECT_EQ(h.drive->power_state(), P::kOperationEnabled);
}

TEST(VirtualDriveCia402, InjectedFaultSendsEmcyAndResetNeedsAnEdge) {
    DriveHarness h;
    h.bring_up_with_emask_mapping();
    ASSERT_EQ(h.sdo_write(0x6060, 0, 3, 1), A::kNone);
    h.enable();
    h.clear();
    h.world.faults.drive_fault_code = 0x2310;
    h.world.faults.drive_fault_serial += 1;
    h.cycle(10'000, 0x0F, 0, false);
    auto e = emcys(h);
    ASSERT_EQ(e.size(), 1U);
    EXPECT_EQ(e[0].code, 0x2310);
    EXPECT_EQ(e[0].error_register, 0x03);  // generic + current
    EXPECT_EQ(h.sdo_read(0x603F, 0), 0x2310U);
    EXPECT_EQ(h.sdo_read(0x1001, 0), 0x03U);
    EXPECT_EQ(h.sdo_read(0x1003, 1), 0x2310U);
    h.cycle(50'000, 0x0F, 0, false);
    EXPECT_EQ(h.drive->power_state(), P::kFault);  // fault reaction ended at standstill
    h.cycle(50'000, 0x80, 0, false);               // bit 7 rises: reset
    EXPECT_EQ(h.drive->power_state(), P::kSwitchOnDisabled);
    e = emcys(h);
    ASSERT_EQ(e.size(), 2U);
    EXPECT_EQ(e[1].code, 0x0000);
    EXPECT_EQ(e[1].error_register, 0x00);
    // A second fault while bit 7 stays high is not reset by it.
    h.world.faults.drive_fault_code = 0x4310;
    h.world.faults.drive_fault_serial += 1;
    h.cycle(50'000, 0x80, 0, false);
    EXPECT_EQ(h.drive->power_state(), P::kFault);
    h.cycle(20'000, 0x00, 0, false);
    h.cycle(20'000, 0x80, 0, false);
    EXPECT_EQ(h.drive->power_state(), P::kSwitchOnDisabled);
}

TEST(VirtualDriveCia402, ProfileVelocityStatusBits) {
    DriveHarness h;
    h.bring_up_with_emask_mapping();
    ASSERT_EQ(h.sdo_write(0x6060, 0, 3, 1), A::kNone);
    h.enable();
    h.cycle(20'000, 0x0F, 0, false);
    EXPECT_NE(h.drive->statusword() & ds::sw::kSpeedZero, 0);
    const auto v = static_cast<std::int32_t>(36 * counts_per_deg());
    h.cycle(100'000, 0x0F, v, false);
    EXPECT_EQ(h.drive->statusword() & ds::sw::kTargetReached, 0);  // still ramping (90 deg/s²)
    EXPECT_EQ(h.drive->statusword() & ds::sw::kSpeedZero, 0);
    h.cycle(900'000, 0x0F, v, false);
    EXPECT_NE(h.drive->statusword() & ds::sw::kTargetReached, 0);
    EXPECT_EQ(h.drive->statusword() & ds::sw::kMaxSlippage, 0);
    EXPECT_GT(h.drive->velocity_deg_per_s(), 35.9);
    EXPECT_LT(h.drive->velocity_deg_per_s(), 36.1);
    h.cycle(600'000, 0x10F, v, false);  // halt
    EXPECT_LT(std::fabs(h.drive->velocity_deg_per_s()), 0.2);
    EXPECT_NE(h.drive->statusword() & ds::sw::kTargetReached, 0);
}

TEST(VirtualDriveCia402, ProfilePositionHandshakeAndTargetReached) {
    DriveHarness h;
    h.bring_up_with_emask_mapping();
    ASSERT_EQ(h.sdo_write(0x6060, 0, 1, 1), A::kNone);
    h.enable(true);
    EXPECT_EQ(h.drive->statusword() & ds::sw::kSetPointAcknowledge, 0);
    const auto target = static_cast<std::int32_t>(45 * counts_per_deg());
    h.cycle(20'000, 0x3F, target, true);  // bit 4 + immediate
    EXPECT_NE(h.drive->statusword() & ds::sw::kSetPointAcknowledge, 0);
    EXPECT_EQ(h.drive->statusword() & ds::sw::kTargetReached, 0);
    h.cycle(20'000, 0x0F, target, true);
    EXPECT_EQ(h.drive->statusword() & ds::sw::kSetPointAcknowledge, 0);
    h.cycle(3'000'000, 0x0F, target, true);  // 45 deg at 30 deg/s, 90 deg/s²: ~1.8 s
    EXPECT_NE(h.drive->statusword() & ds::sw::kTargetReached, 0);
    EXPECT_GE(h.drive->position_actual_counts(), target - 29);  // 0x6067 = 0.01 deg
    EXPECT_LE(h.drive->position_actual_counts(), target + 29);
    // Relative move of -10 deg.
    const auto rel = static_cast<std::int32_t>(-10 * counts_per_deg());
    h.cycle(20'000, 0x7F, rel, true);
    h.cycle(2'000'000, 0x0F, rel, true);
    EXPECT_NEAR(h.drive->position_actual_counts(), target + rel, 30);
}

TEST(VirtualDriveCia402, HomingMethod19LatchesTheSwitchEdge) {
    auto o = DriveHarness::quiet_options();
    o.initial_angle_deg = 10;
    o.home_switch_start_deg = 30;
    DriveHarness h(o);
    h.bring_up_with_emask_mapping();
    ASSERT_EQ(h.sdo_write(0x6098, 0, 19, 1), A::kNone);
    ASSERT_EQ(h.sdo_write(0x6060, 0, 6, 1), A::kNone);
    h.enable(true);
    EXPECT_EQ(h.drive->statusword() & 0x3400, 0x0400);  // not started
    h.cycle(20'000, 0x1F, 0, true);
    EXPECT_EQ(h.drive->statusword() & 0x3400, 0x0000);  // running
    h.cycle(8'000'000, 0x1F, 0, true);
    EXPECT_EQ(h.drive->statusword() & 0x3400, 0x1400);
    EXPECT_DOUBLE_EQ(h.drive->encoder_offset_counts(), 30 * counts_per_deg());
    // Stopped just past the edge, on the negative side of it (final approach -).
    EXPECT_LT(h.drive->angle_deg(), 30.0);
    EXPECT_GT(h.drive->angle_deg(), 29.95);  // 2 deg/s stopped at 90 deg/s²: 0.022 deg
    EXPECT_FALSE(h.drive->home_switch_active());
}

TEST(VirtualDriveCia402, HomingMethod20FromInsideTheSwitch) {
    auto o = DriveHarness::quiet_options();
    o.initial_angle_deg = 92;  // inside [90, 95)
    DriveHarness h(o);
    h.bring_up_with_emask_mapping();
    ASSERT_TRUE(h.drive->home_switch_active());
    ASSERT_EQ(h.sdo_write(0x6098, 0, 20, 1), A::kNone);
    ASSERT_EQ(h.sdo_write(0x607C, 0, 1000, 4), A::kNone);  // home offset
    ASSERT_EQ(h.sdo_write(0x6060, 0, 6, 1), A::kNone);
    h.enable(true);
    h.cycle(20'000, 0x1F, 0, true);
    h.cycle(8'000'000, 0x1F, 0, true);
    EXPECT_EQ(h.drive->statusword() & 0x3400, 0x1400);
    EXPECT_DOUBLE_EQ(h.drive->encoder_offset_counts(), 90 * counts_per_deg() - 1000);
    EXPECT_GT(h.drive->angle_deg(), 90.0);  // final approach +: stopped inside the switch
    EXPECT_LT(h.drive->angle_deg(), 90.05);
    EXPECT_TRUE(h.drive->home_switch_active());
}

TEST(VirtualDriveCia402, StallGivesSlippageThenFollowingErrorFault) {
    DriveHarness h;
    h.bring_up_with_emask_mapping();
    ASSERT_EQ(h.sdo_write(0x6060, 0, 3, 1), A::kNone);
    h.enable();
    const auto v = static_cast<std::int32_t>(36 * counts_per_deg());
    h.cycle(1'000'000, 0x0F, v, false);
    h.clear();
    h.world.faults.drive_stall = true;
    const drivers::MonotonicUs t0 = h.now_us;
    const double stalled_at_deg = h.drive->angle_deg();
    h.cycle(150'000, 0x0F, v, false);
    EXPECT_EQ(h.drive->statusword() & ds::sw::kMaxSlippage, 0);  // within 0x6066 = 200 ms
    h.cycle(100'000, 0x0F, v, false);
    EXPECT_NE(h.drive->statusword() & ds::sw::kMaxSlippage, 0);
    EXPECT_EQ(h.drive->power_state(), P::kOperationEnabled);
    h.cycle(1'000'000, 0x0F, v, false);
    const auto e = emcys(h);
    ASSERT_EQ(e.size(), 1U);
    EXPECT_EQ(e[0].code, 0x8611);
    EXPECT_EQ(e[0].error_register, 0x21);  // generic + device profile
    const auto t_emcy = h.frames_with_id(0x081)[0].t_us;
    EXPECT_GE(t_emcy - t0, 1'200'000U);  // 0x6066 + following_error_fault_ms
    EXPECT_LE(t_emcy - t0, 1'210'000U);
    h.cycle(200'000, 0x0F, v, false);  // the fault reaction's ramp
    EXPECT_EQ(h.drive->power_state(), P::kFault);
    EXPECT_EQ(h.drive->angle_deg(), stalled_at_deg);  // jammed: not one step further
}

TEST(VirtualDriveCia402, HeartbeatConsumerTimeoutFaultsAndDropsToPreOp) {
    DriveHarness h;
    h.bring_up_with_emask_mapping();
    ASSERT_EQ(h.sdo_write(0x1016, 1, (127U << 16) | 300U, 4), A::kNone);
    ASSERT_EQ(h.sdo_write(0x6060, 0, 3, 1), A::kNone);
    const auto master_hb = *co::encode_heartbeat({127, co::NmtState::kOperational});
    h.deliver(master_hb);
    h.enable();
    h.deliver(master_hb);
    h.clear();
    const drivers::MonotonicUs t0 = h.now_us;
    h.cycle(290'000, 0x0F, 0, false);
    EXPECT_EQ(h.count_id(0x081), 0U);
    h.cycle(30'000, 0x0F, 0, false);
    const auto e = emcys(h);
    ASSERT_EQ(e.size(), 1U);
    EXPECT_EQ(e[0].code, 0x8130);
    EXPECT_GE(h.frames_with_id(0x081)[0].t_us - t0, 300'000U);
    EXPECT_LE(h.frames_with_id(0x081)[0].t_us - t0, 300'200U);
    EXPECT_EQ(h.drive->nmt_state(), co::NmtState::kPreOperational);  // 0x1029:1 = 0
    h.run_us(100'000);
    EXPECT_EQ(h.drive->power_state(), P::kFault);
}

}  // namespace
}  // namespace emask::sim::testing
