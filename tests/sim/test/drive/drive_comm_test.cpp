// CiA 301 behaviour of the virtual drive, frame by frame: boot, NMT, SDO
// access and abort codes, heartbeat, the PDO remap rules, SYNC-driven TPDOs.
#include <gtest/gtest.h>

#include "drive_test_support.hpp"
#include "emask/protocol/canopen/emcy.hpp"
#include "emask/protocol/canopen/pdo.hpp"

namespace emask::sim::testing {
namespace {

using A = co::SdoAbortCode;

TEST(VirtualDriveComm, BootUpFollowsPowerOnDelayThenPreOperational) {
    DriveHarness h;
    EXPECT_FALSE(h.drive->nmt_state().has_value());
    const drivers::MonotonicUs t0 = h.now_us;
    h.run_us(49'000);
    EXPECT_EQ(h.count_id(0x701), 0U);
    h.run_us(2'000);
    const auto boot = h.frames_with_id(0x701);
    ASSERT_EQ(boot.size(), 1U);
    EXPECT_EQ(boot[0].frame.len, 1);
    EXPECT_EQ(boot[0].frame.data[0], 0x00);
    EXPECT_GE(boot[0].t_us, t0 + 50'000);
    EXPECT_LE(boot[0].t_us, t0 + 50'100);
    EXPECT_EQ(h.drive->nmt_state(), co::NmtState::kPreOperational);
    EXPECT_EQ(h.drive->power_state(), ds::PowerState::kSwitchOnDisabled);
}

TEST(VirtualDriveComm, AlreadyBootedDriveSendsNoBootUpButAnswersSdo) {
    auto o = DriveHarness::quiet_options();
    o.already_booted = true;
    DriveHarness h(o);
    h.run_us(200'000);
    EXPECT_EQ(h.count_id(0x701), 0U);
    EXPECT_EQ(h.sdo_read(0x1000, 0), 0x00020192U);
}

TEST(VirtualDriveComm, SdoReadsAndAbortCodes) {
    DriveHarness h;
    h.run_us(100'000);
    A abort = A::kNone;
    EXPECT_EQ(h.sdo_read(0x1000, 0, &abort), 0x00020192U);
    EXPECT_EQ(abort, A::kNone);
    EXPECT_EQ(h.sdo_read(0x6502, 0), 0x25U);
    EXPECT_EQ(h.sdo_read(0x608F, 1), 1U << 20);
    h.sdo_read(0x2000, 0, &abort);
    EXPECT_EQ(abort, A::kObjectDoesNotExist);
    h.sdo_read(0x1018, 9, &abort);
    EXPECT_EQ(abort, A::kNoSubIndex);
    EXPECT_EQ(h.sdo_write(0x1000, 0, 1, 4), A::kReadOnly);
    EXPECT_EQ(h.sdo_write(0x6041, 0, 1, 2), A::kReadOnly);
    EXPECT_EQ(h.sdo_write(0x6060, 0, 3, 2), A::kLengthTooHigh);
    EXPECT_EQ(h.sdo_write(0x6083, 0, 3, 2), A::kLengthTooLow);
    EXPECT_EQ(h.sdo_write(0x6060, 0, 2, 1), A::kValueInvalid);  // velocity mode vl: not supported
    EXPECT_EQ(h.sdo_write(0x6098, 0, 1, 1), A::kValueInvalid);  // homing method 1: not supported
    EXPECT_EQ(h.sdo_write(0x6083, 0, 0, 4), A::kValueTooLow);
    EXPECT_EQ(h.sdo_write(0x605A, 0, 3, 2), A::kValueInvalid);
    EXPECT_EQ(h.sdo_write(0x6060, 0, 3, 1), A::kNone);
    EXPECT_EQ(h.sdo_read(0x6060, 0), 3U);
    h.run_us(1'000);
    EXPECT_EQ(h.sdo_read(0x6061, 0), 3U);  // the display follows at the next physics step
}

TEST(VirtualDriveComm, HeartbeatPeriodAndStopFault) {
    DriveHarness h;
    h.run_us(100'000);
    ASSERT_EQ(h.sdo_write(0x1017, 0, 100, 2), A::kNone);
    h.clear();
    h.run_us(1'000'000);
    const auto hb = h.frames_with_id(0x701);
    ASSERT_GE(hb.size(), 9U);
    ASSERT_LE(hb.size(), 11U);
    for (std::size_t i = 1; i < hb.size(); ++i) {
        EXPECT_GE(hb[i].t_us - hb[i - 1].t_us, 100'000U);
        EXPECT_LE(hb[i].t_us - hb[i - 1].t_us, 100'100U);
        EXPECT_EQ(hb[i].frame.data[0], 0x7F);  // pre-operational
    }
    h.world.faults.drive_heartbeat_stop = true;
    h.clear();
    h.run_us(500'000);
    EXPECT_EQ(h.count_id(0x701), 0U);
    h.world.faults.drive_heartbeat_stop = false;
    h.run_us(200'000);
    EXPECT_GE(h.count_id(0x701), 1U);
}

TEST(VirtualDriveComm, PdoRemapRulesAsCanopenNode) {
    DriveHarness h;
    h.run_us(100'000);
    // TPDO1 is valid by default: its mapping is locked.
    EXPECT_EQ(h.sdo_write(0x1A00, 0, 0, 1), A::kValueInvalid);
    EXPECT_EQ(h.sdo_write(0x1A00, 1, 0x60640020, 4), A::kValueInvalid);
    // The COB-ID cannot change while valid.
    EXPECT_EQ(h.sdo_write(0x1800, 1, 0x40000190, 4), A::kValueInvalid);
    ASSERT_EQ(h.sdo_write(0x1800, 1, 0xC0000181, 4), A::kNone);
    // Entries only while sub0 = 0.
    EXPECT_EQ(h.sdo_write(0x1A00, 1, 0x60640020, 4), A::kValueInvalid);
    ASSERT_EQ(h.sdo_write(0x1A00, 0, 0, 1), A::kNone);
    // An empty PDO cannot be enabled.
    EXPECT_EQ(h.sdo_write(0x1800, 1, 0x40000181, 4), A::kValueInvalid);
    EXPECT_EQ(h.sdo_write(0x1A00, 1, 0x60830020, 4), A::kNotMappable);  // not a PDO object
    EXPECT_EQ(h.sdo_write(0x1A00, 1, 0x60640010, 4), A::kNone);         // 16 of 32 bits: allowed
    EXPECT_EQ(h.sdo_write(0x1A00, 1, 0x20000020, 4), A::kObjectDoesNotExist);
    EXPECT_EQ(h.sdo_write(0x1A00, 1, 0x60990120, 4), A::kNotMappable);
    EXPECT_EQ(h.sdo_write(0x1600, 1, 0x60410010, 4), A::kValueInvalid);  // RPDO1 still valid
    ASSERT_EQ(h.sdo_write(0x1A00, 1, 0x60640020, 4), A::kNone);
    ASSERT_EQ(h.sdo_write(0x1A00, 2, 0x606C0020, 4), A::kNone);
    ASSERT_EQ(h.sdo_write(0x1A00, 3, 0x60410010, 4), A::kNone);
    EXPECT_EQ(h.sdo_write(0x1A00, 0, 3, 1), A::kMappingTooLong);  // 10 bytes
    EXPECT_EQ(h.sdo_write(0x1A00, 0, 9, 1), A::kValueInvalid);    // more than 8 entries
    ASSERT_EQ(h.sdo_write(0x1A00, 0, 2, 1), A::kNone);
    EXPECT_EQ(h.sdo_write(0x1800, 2, 245, 1), A::kValueInvalid);         // reserved type
    EXPECT_EQ(h.sdo_write(0x1800, 1, 0x20000181, 4), A::kValueInvalid);  // 29-bit id
    ASSERT_EQ(h.sdo_write(0x1800, 1, 0x40000181, 4), A::kNone);
    EXPECT_EQ(h.sdo_read(0x1A00, 0), 2U);
    // RPDOs map only writable objects.
    ASSERT_EQ(h.sdo_write(0x1400, 1, 0x80000201, 4), A::kNone);
    ASSERT_EQ(h.sdo_write(0x1600, 0, 0, 1), A::kNone);
    EXPECT_EQ(h.sdo_write(0x1600, 1, 0x60410010, 4), A::kNotMappable);
}

TEST(VirtualDriveComm, SyncSendsTheInstalledMappingAfterTheDelay) {
    DriveHarness h;
    h.bring_up_with_emask_mapping();
    h.run_us(5'000);
    h.clear();
    const drivers::MonotonicUs t = h.now_us;
    h.sync();
    EXPECT_EQ(h.count_id(0x181), 0U);  // not before tpdo_delay_us
    h.run_us(1'000);
    const auto t1 = h.frames_with_id(0x181);
    const auto t2 = h.frames_with_id(0x281);
    ASSERT_EQ(t1.size(), 1U);
    ASSERT_EQ(t2.size(), 1U);
    EXPECT_GE(t1[0].t_us, t + 200);
    EXPECT_LE(t1[0].t_us, t + 300);
    EXPECT_EQ(h.count_id(0x381), 0U);  // TPDO3/4 were disabled by the setup
    EXPECT_EQ(h.count_id(0x481), 0U);
    const auto p1 = co::decode_tpdo1(t1[0].frame, 1);
    ASSERT_TRUE(p1.ok()) << p1.error().message();
    EXPECT_EQ(p1->statusword & 0x4F, 0x40);  // switch on disabled
    EXPECT_EQ(p1->position_actual_counts, h.drive->position_actual_counts());
    const auto p2 = co::decode_tpdo2(t2[0].frame, 1);
    ASSERT_TRUE(p2.ok()) << p2.error().message();
    EXPECT_EQ(p2->mode_display, 0);
}

TEST(VirtualDriveComm, NmtStopSilencesSdoAndPdosResetNodeReboots) {
    DriveHarness h;
    h.bring_up_with_emask_mapping();
    h.nmt(co::NmtCommand::kStop);
    EXPECT_EQ(h.drive->nmt_state(), co::NmtState::kStopped);
    h.clear();
    h.sync();
    h.run_us(2'000);
    EXPECT_EQ(h.count_id(0x181), 0U);
    A abort = A::kNone;
    h.sdo_read(0x1000, 0, &abort);
    EXPECT_EQ(abort, A::kTimeout);         // no answer at all
    h.nmt(co::NmtCommand::kResetNode, 0);  // broadcast
    EXPECT_FALSE(h.drive->nmt_state().has_value());
    h.run_us(19'000);
    EXPECT_EQ(h.count_id(0x701), 0U);
    h.run_us(2'000);
    EXPECT_EQ(h.count_id(0x701), 1U);
    EXPECT_EQ(h.sdo_read(0x1A00, 0), 1U);  // vendor default mapping is back
    h.nmt(co::NmtCommand::kStart, 2);      // another node: ignored
    EXPECT_EQ(h.drive->nmt_state(), co::NmtState::kPreOperational);
}

TEST(VirtualDriveComm, ShortRpdoIsDroppedWithEmcy8210) {
    DriveHarness h;
    h.bring_up_with_emask_mapping();
    h.clear();
    const std::uint8_t bytes[] = {0x06, 0x00, 0x00};
    h.deliver(*co::make_frame(0x201, protocol::ByteSpan(bytes, 3)));
    h.sync();
    const auto emcy = h.frames_with_id(0x081);
    ASSERT_EQ(emcy.size(), 1U);
    const auto e = co::decode_emcy(emcy[0].frame);
    ASSERT_TRUE(e.ok());
    EXPECT_EQ(e->code, 0x8210);
    EXPECT_EQ(h.drive->controlword(), 0);  // not applied
}

}  // namespace
}  // namespace emask::sim::testing
