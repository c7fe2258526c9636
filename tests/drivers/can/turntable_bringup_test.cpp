// Turntable bring-up against the scripted drive: NMT, SDO probe, PDO
// mapping writes, heartbeat, SYNC; the power state machine from every state.
#include <gtest/gtest.h>

#include <vector>

#include "emask/protocol/canopen/drive_setup.hpp"
#include "turntable_sim.hpp"

namespace emask::drivers::testing {
namespace {

namespace co = emask::protocol::canopen;

TEST(TurntableBringUpTest, DriveThatBootedBeforeUsIsProbedNotAwaited) {
    PeerOptions p;
    p.booted = true;  // never sends boot-up again
    p.initial_nmt = co::NmtState::kOperational;
    Sim sim(p);
    const MonotonicUs t0 = sim.now();
    ASSERT_TRUE(sim.bring_up());
    EXPECT_LT(sim.now() - t0, 500'000U);  // probe and configure, no boot-up wait
    EXPECT_EQ(sim.peer.nmt(), co::NmtState::kOperational);
    EXPECT_EQ(sim.st().device_type, 0x00020192U);
    ASSERT_TRUE(sim.st().supported_modes.has_value());
    EXPECT_EQ(*sim.st().supported_modes, 0x25U);
    // The first frames: our heartbeat, NMT pre-operational to node 1, SDO read of 0x1000.
    const auto& log = sim.net.log();
    ASSERT_GE(log.size(), 3U);
    EXPECT_EQ(log[0].frame.can_id, 0x77FU);
    EXPECT_EQ(log[1].frame.can_id, 0x000U);
    EXPECT_EQ(log[1].frame.data[0], 0x80);
    EXPECT_EQ(log[1].frame.data[1], 1);
    EXPECT_EQ(log[2].frame.can_id, 0x601U);
    EXPECT_EQ(log[2].frame.data[0], 0x40);
    EXPECT_EQ(log[2].frame.data[1], 0x00);
    EXPECT_EQ(log[2].frame.data[2], 0x10);
    // Running: SYNC every 10 ms and the emask TPDO layout from the drive.
    sim.run_for(100'000);
    EXPECT_GE(sim.st().syncs_sent, 10U);
    EXPECT_GE(sim.st().tpdos_received, 9U);
    EXPECT_EQ(sim.peer.pdo_length_errors(), 0);
    // Passive: no RPDO until a command.
    for (const auto& e : sim.net.log()) EXPECT_NE(e.frame.can_id, 0x201U) << "RPDO1 sent without a command";
}

TEST(TurntableBringUpTest, DriveThatBootsLaterIsFoundByRetries) {
    PeerOptions p;
    p.booted = false;
    p.boot_at_us = 1'800'000;  // 0.8 s after the master starts
    Sim sim(p);
    ASSERT_TRUE(sim.bring_up());
    EXPECT_GE(sim.now(), 1'800'000U);
    EXPECT_LT(sim.now(), 2'300'000U);
    EXPECT_FALSE(sim.st().faulted());
}

TEST(TurntableBringUpTest, ResetCommunicationWaitsForBootUp) {
    TurntableConfig c = fast_config();
    c.reset_communication_on_start = true;
    Sim sim({}, c);
    ASSERT_TRUE(sim.table->start());
    sim.step();
    EXPECT_EQ(sim.st().phase, TurntablePhase::kResetting);
    ASSERT_TRUE(sim.run_until([&] { return sim.st().phase == TurntablePhase::kRunning; }, 2'000'000));
    const auto& log = sim.net.log();
    bool reset_sent = false;
    bool boot_up_seen = false;
    for (const auto& e : log) {
        if (e.frame.can_id == 0 && e.frame.data[0] == 0x82 && e.frame.data[1] == 1) reset_sent = true;
        if (e.frame.can_id == 0x701 && e.frame.len == 1 && e.frame.data[0] == 0 && reset_sent)
            boot_up_seen = true;
    }
    EXPECT_TRUE(reset_sent);
    EXPECT_TRUE(boot_up_seen);
}

TEST(TurntableBringUpTest, MappingWritesArriveInTheProtocolsOrder) {
    Sim sim;
    ASSERT_TRUE(sim.bring_up());
    co::DriveSetupParams params;
    params.drive_node = 1;
    params.master_node = 127;
    params.drive_heartbeat_ms = 100;
    params.master_heartbeat_ms = 100;
    params.master_timeout_ms = 300;
    const auto expected = co::drive_setup_writes(params);
    ASSERT_TRUE(expected.ok());
    const auto& writes = sim.peer.sdo_writes();
    // Every write the list names, in its order (the drive has TPDO3/4 and
    // RPDO3/4, so none of the optional ones is skipped), then the profile
    // parameters.
    ASSERT_GE(writes.size(), expected->size() + 3);
    for (std::size_t i = 0; i < expected->size(); ++i) {
        EXPECT_EQ(writes[i].index, (*expected)[i].index) << i;
        EXPECT_EQ(writes[i].sub, (*expected)[i].sub) << i;
        EXPECT_EQ(writes[i].value, (*expected)[i].value) << i;
        EXPECT_EQ(writes[i].size, (*expected)[i].size) << i;
    }
    EXPECT_EQ(writes[expected->size()].index, 0x6083);
    EXPECT_EQ(writes[expected->size() + 1].index, 0x6084);
    EXPECT_EQ(writes[expected->size() + 2].index, 0x6081);
    // The drive (which refuses out-of-order remaps) now runs the emask mapping.
    EXPECT_EQ(sim.peer.od_u32(0x1A00, 0), 2U);
    EXPECT_EQ(sim.peer.od_u32(0x1A00, 1), 0x60410010U);
    EXPECT_EQ(sim.peer.od_u32(0x1A00, 2), 0x60640020U);
    EXPECT_EQ(sim.peer.od_u32(0x1600, 2), 0x60FF0020U);
    EXPECT_EQ(sim.peer.od_u32(0x1601, 2), 0x607A0020U);
    EXPECT_EQ(sim.peer.od_u32(0x1017, 0), 100U);
    EXPECT_EQ(sim.peer.od_u32(0x1016, 1), (127U << 16) | 300U);
    // Accel 180 deg/s^2 = 524288 counts/s^2; PP velocity 90 deg/s = 262144 counts/s.
    EXPECT_EQ(sim.peer.od_u32(0x6083, 0), 524288U);
    EXPECT_EQ(sim.peer.od_u32(0x6081, 0), 262144U);
}

TEST(TurntableBringUpTest, RemapInOperationalWouldBeRefused) {
    // The master sends NMT pre-operational first: check the peer would have
    // refused otherwise, so the bring-up test above can fail.
    MemoryCanNetwork net;
    Cia402Peer peer(net, PeerOptions{});
    const std::array<std::uint8_t, 4> v{0x81, 0x01, 0x00, 0xC0};
    EXPECT_EQ(peer.write(0x1800, 1, v), co::SdoAbortCode::kDeviceState);
}

class TurntableEnableTest : public ::testing::TestWithParam<ds::PowerState> {};

std::string state_test_name(const ::testing::TestParamInfo<ds::PowerState>& param) {
    std::string name = ds::to_string(param.param);
    for (char& ch : name)
        if (ch == '-' || ch == ' ') ch = '_';
    return name;
}

TEST_P(TurntableEnableTest, ReachesOperationEnabledFromEveryState) {
    PeerOptions p;
    p.initial_power = GetParam();
    Sim sim(p);
    ASSERT_TRUE(sim.bring_up());
    ASSERT_TRUE(sim.enable()) << "stuck in " << ds::to_string(sim.peer.power()) << ", fault "
                              << sim.st().fault_text();
    EXPECT_EQ(sim.peer.power(), ds::PowerState::kOperationEnabled);
    EXPECT_TRUE(sim.st().enabled);
    EXPECT_FALSE(sim.st().faulted());
    const bool from_fault =
        GetParam() == ds::PowerState::kFault || GetParam() == ds::PowerState::kFaultReactionActive;
    EXPECT_EQ(sim.peer.fault_reset_edges(), from_fault ? 1 : 0);
    if (from_fault) {
        // Bit 7 was low for at least one SYNC before it rose.
        EXPECT_GE(sim.peer.min_bit7_low_syncs_before_edge(), 1);
    }
}

INSTANTIATE_TEST_SUITE_P(AllStates, TurntableEnableTest,
                         ::testing::Values(ds::PowerState::kNotReadyToSwitchOn,
                                           ds::PowerState::kSwitchOnDisabled,
                                           ds::PowerState::kReadyToSwitchOn, ds::PowerState::kSwitchedOn,
                                           ds::PowerState::kOperationEnabled,
                                           ds::PowerState::kQuickStopActive,
                                           ds::PowerState::kFaultReactionActive, ds::PowerState::kFault),
                         state_test_name);

TEST(TurntableEnableTest, FaultResetUsesTheBit7EdgeAndStopsInSwitchOnDisabled) {
    PeerOptions p;
    p.initial_power = ds::PowerState::kFault;
    Sim sim(p);
    ASSERT_TRUE(sim.bring_up());
    sim.run_for(50'000);
    EXPECT_EQ(sim.st().fault, TurntableFault::kDriveFault);  // seen, not acted on: passive
    EXPECT_EQ(sim.peer.fault_reset_edges(), 0);
    ASSERT_TRUE(sim.table->fault_reset());
    ASSERT_TRUE(sim.settle(1'000'000));
    EXPECT_FALSE(sim.st().faulted());
    EXPECT_EQ(sim.peer.power(), ds::PowerState::kSwitchOnDisabled);
    EXPECT_EQ(sim.peer.fault_reset_edges(), 1);
    EXPECT_GE(sim.peer.min_bit7_low_syncs_before_edge(), 1);
    sim.run_for(200'000);
    EXPECT_EQ(sim.peer.power(), ds::PowerState::kSwitchOnDisabled);  // stays there
}

TEST(TurntableEnableTest, PersistingFaultIsReportedAfterBoundedAttempts) {
    PeerOptions p;
    p.initial_power = ds::PowerState::kFault;
    p.sticky_fault = true;
    TurntableConfig c = fast_config();
    c.fault_reset_attempts = 3;
    Sim sim(p, c);
    ASSERT_TRUE(sim.bring_up());
    ASSERT_TRUE(sim.table->enable());
    ASSERT_TRUE(sim.run_until([&] { return sim.st().faulted(); }, 2'000'000));
    EXPECT_EQ(sim.st().fault, TurntableFault::kFaultPersists);
    EXPECT_EQ(sim.peer.fault_reset_edges(), 3);
    EXPECT_NE(std::string(sim.st().fault_text()).find("3 reset edges"), std::string::npos)
        << sim.st().fault_text();
}

TEST(TurntableEnableTest, DisableShutsDown) {
    Sim sim;
    ASSERT_TRUE(sim.bring_up());
    ASSERT_TRUE(sim.enable());
    ASSERT_TRUE(sim.table->disable());
    ASSERT_TRUE(sim.settle(500'000));
    EXPECT_EQ(sim.peer.power(), ds::PowerState::kReadyToSwitchOn);
    EXPECT_FALSE(sim.st().faulted());
}

}  // namespace
}  // namespace emask::drivers::testing
