// Turntable faults against the scripted drive: heartbeat loss, EMCY, node
// reset, NMT state, silence, bus-off, refused and missing objects, config.
#include <gtest/gtest.h>

#include <string>

#include "turntable_sim.hpp"

namespace emask::drivers::testing {
namespace {

namespace co = emask::protocol::canopen;

bool contains(const char* text, const char* part) {
    return std::string(text).find(part) != std::string::npos;
}

bool sync_sent_after(const MemoryCanNetwork& net, MonotonicUs t) {
    for (const auto& e : net.log())
        if (e.frame.can_id == 0x080 && e.sent_us > t) return true;
    return false;
}

TEST(TurntableFaultTest, HeartbeatLossFaultsWithinTheConsumerTimeout) {
    Sim sim;  // heartbeat_timeout_ms = 300, drive heartbeat 100 ms
    ASSERT_TRUE(sim.bring_up());
    ASSERT_TRUE(sim.enable());
    ASSERT_TRUE(sim.table->spin(20.0));
    sim.run_for(500'000);
    sim.peer.stop_heartbeat();  // PDOs keep coming: only the heartbeat is gone
    const MonotonicUs last = sim.peer.last_heartbeat_us();
    ASSERT_TRUE(sim.run_until([&] { return sim.st().faulted(); }, 1'000'000));
    EXPECT_EQ(sim.st().fault, TurntableFault::kHeartbeatLost);
    EXPECT_GT(sim.st().fault_us - last, 300'000U);                    // not before the timeout ...
    EXPECT_LE(sim.st().fault_us - last, 300'000U + 2 * sim.step_us);  // ... and at once after it
    EXPECT_TRUE(contains(sim.st().fault_text(), "node 1")) << sim.st().fault_text();
    EXPECT_TRUE(contains(sim.st().fault_text(), "heartbeat_timeout_ms")) << sim.st().fault_text();
    EXPECT_EQ(sim.st().phase, TurntablePhase::kFailed);
    // We go silent too (SYNC, heartbeat), so the drive's own consumer acts.
    sim.run_for(400'000);
    EXPECT_FALSE(sync_sent_after(sim.net, sim.st().fault_us + 1));
    EXPECT_EQ(sim.peer.power(), ds::PowerState::kFault);
    // And commands say why they cannot run.
    const Status s = sim.table->spin(10);
    EXPECT_EQ(s.code(), StatusCode::kBadState);
}

TEST(TurntableFaultTest, EmcyFaultsWithTheCodeRecordedAndEnableRecovers) {
    Sim sim;
    ASSERT_TRUE(sim.bring_up());
    ASSERT_TRUE(sim.enable());
    ASSERT_TRUE(sim.table->spin(30.0));
    sim.run_for(300'000);
    sim.peer.inject_fault(0x2310);  // continuous over-current
    ASSERT_TRUE(sim.run_until([&] { return sim.st().faulted(); }, 100'000));
    EXPECT_EQ(sim.st().fault, TurntableFault::kEmergency);
    EXPECT_EQ(sim.st().emcy_code, 0x2310);
    EXPECT_EQ(sim.st().emcy_error_register, 0x01);
    EXPECT_TRUE(contains(sim.st().fault_text(), "EMCY 0x2310")) << sim.st().fault_text();
    const auto& master = sim.table->master();
    ASSERT_GE(master.emcy_count(), 1U);
    const EmcyRecord& r = master.emcy(master.emcy_count() - 1);
    EXPECT_EQ(r.code, 0x2310);
    EXPECT_EQ(r.manufacturer[0], 0xDE);
    EXPECT_EQ(r.manufacturer[1], 0xAD);
    sim.run_for(50'000);
    EXPECT_EQ(sim.peer.power(), ds::PowerState::kFault);
    EXPECT_EQ(sim.peer.fault_reset_edges(), 0);  // no automatic reset

    ASSERT_TRUE(sim.enable());  // explicit: fault reset edge, then the walk
    EXPECT_EQ(sim.peer.fault_reset_edges(), 1);
    EXPECT_FALSE(sim.st().faulted());
    EXPECT_EQ(master.emcy(master.emcy_count() - 1).code, 0x0000);  // the drive's "error reset"
}

TEST(TurntableFaultTest, EmcyWithoutDriveFaultQuickStops) {
    Sim sim;
    ASSERT_TRUE(sim.bring_up());
    ASSERT_TRUE(sim.enable());
    ASSERT_TRUE(sim.table->spin(30.0));
    sim.run_for(400'000);
    sim.peer.emit_emcy(0x8120, 0x11);  // CAN error passive: the drive itself keeps running
    ASSERT_TRUE(sim.run_until([&] { return sim.peer.power() == ds::PowerState::kQuickStopActive; }, 100'000));
    EXPECT_EQ(sim.st().fault, TurntableFault::kEmergency);
    EXPECT_EQ(sim.st().emcy_code, 0x8120);
    sim.run_for(500'000);
    EXPECT_LT(std::fabs(deg_of(sim.peer.velocity_counts_per_s())), 0.2);
}

TEST(TurntableFaultTest, QuickStopIsNotAFault) {
    Sim sim;
    ASSERT_TRUE(sim.bring_up());
    ASSERT_TRUE(sim.enable());
    ASSERT_TRUE(sim.table->quick_stop());
    ASSERT_TRUE(sim.settle(1'000'000));
    EXPECT_EQ(sim.peer.power(), ds::PowerState::kQuickStopActive);
    EXPECT_FALSE(sim.st().faulted());
}

TEST(TurntableFaultTest, DriveRebootWhileRunning) {
    Sim sim;
    ASSERT_TRUE(sim.bring_up());
    sim.run_for(100'000);
    sim.peer.reboot();
    ASSERT_TRUE(sim.run_until([&] { return sim.st().faulted(); }, 100'000));
    EXPECT_EQ(sim.st().fault, TurntableFault::kNodeReset);
    // enable() brings it up again from scratch.
    ASSERT_TRUE(sim.table->enable());
    ASSERT_TRUE(sim.run_until([&] { return sim.st().enabled; }, 2'000'000)) << sim.st().fault_text();
}

TEST(TurntableFaultTest, DriveLeavingOperational) {
    Sim sim;
    ASSERT_TRUE(sim.bring_up());
    auto other = sim.net.attach("other master");
    const std::array<std::uint8_t, 2> stop{0x02, 0x01};
    ASSERT_TRUE(other->send(*make_can_frame(0x000, stop)));
    ASSERT_TRUE(sim.run_until([&] { return sim.st().faulted(); }, 300'000));
    // PDOs stop at once; whichever the master notices first names it.
    EXPECT_TRUE(sim.st().fault == TurntableFault::kNmtState || sim.st().fault == TurntableFault::kPdoTimeout)
        << to_string(sim.st().fault);
}

TEST(TurntableFaultTest, SilentPdosFault) {
    Sim sim;
    ASSERT_TRUE(sim.bring_up());
    sim.run_for(100'000);
    const MonotonicUs t0 = sim.now();
    sim.peer.go_silent();
    ASSERT_TRUE(sim.run_until([&] { return sim.st().faulted(); }, 500'000));
    EXPECT_EQ(sim.st().fault, TurntableFault::kPdoTimeout);
    EXPECT_GT(sim.st().fault_us - t0, 40'000U);  // 5 SYNC periods after the last TPDO
    EXPECT_LE(sim.st().fault_us - t0, 51'000U);
}

TEST(TurntableFaultTest, NoAnswerToTheProbe) {
    PeerOptions p;
    p.answer_sdo = false;
    TurntableConfig c = fast_config();
    c.boot_timeout_ms = 1000;
    Sim sim(p, c);
    const MonotonicUs t0 = sim.now();
    ASSERT_TRUE(sim.table->start());
    ASSERT_TRUE(sim.run_until([&] { return sim.st().faulted(); }, 3'000'000));
    EXPECT_EQ(sim.st().fault, TurntableFault::kNoResponse);
    EXPECT_GE(sim.st().fault_us - t0, 1'000'000U);
    EXPECT_LE(sim.st().fault_us - t0, 1'000'000U + 200'000U + sim.step_us);  // + one SDO timeout
    EXPECT_TRUE(contains(sim.st().fault_text(), "turntable.node_id")) << sim.st().fault_text();
    EXPECT_EQ(sim.st().phase, TurntablePhase::kFailed);
}

TEST(TurntableFaultTest, NotADrive) {
    PeerOptions p;
    p.device_type = 0x00000191;  // CiA 401 I/O module
    Sim sim(p);
    ASSERT_TRUE(sim.table->start());
    ASSERT_TRUE(sim.run_until([&] { return sim.st().faulted(); }, 1'000'000));
    EXPECT_EQ(sim.st().fault, TurntableFault::kNotADrive);
    EXPECT_TRUE(contains(sim.st().fault_text(), "0x00000191")) << sim.st().fault_text();
}

TEST(TurntableFaultTest, MissingRequiredObjectIsNamed) {
    PeerOptions p;
    p.missing_object = 0x6081;
    Sim sim(p);
    ASSERT_TRUE(sim.table->start());
    ASSERT_TRUE(sim.run_until([&] { return sim.st().faulted(); }, 1'000'000));
    EXPECT_EQ(sim.st().fault, TurntableFault::kSdoAbort);
    EXPECT_EQ(sim.st().sdo_index, 0x6081);
    EXPECT_EQ(sim.st().sdo_abort_code, 0x06020000U);
    EXPECT_TRUE(contains(sim.st().fault_text(), "0x6081")) << sim.st().fault_text();
}

TEST(TurntableFaultTest, MissingOptionalPdoIsSkipped) {
    PeerOptions p;
    p.missing_object = 0x1A03;  // a drive with three TPDOs
    Sim sim(p);
    ASSERT_TRUE(sim.bring_up()) << sim.st().fault_text();
    EXPECT_FALSE(sim.st().faulted());
}

TEST(TurntableFaultTest, BusOffIsACommunicationFault) {
    Sim sim;
    ASSERT_TRUE(sim.bring_up());
    sim.bus->force_bus_off(true);
    ASSERT_TRUE(sim.run_until([&] { return sim.st().faulted(); }, 100'000));
    EXPECT_EQ(sim.st().fault, TurntableFault::kBusOff);
    EXPECT_EQ(sim.st().phase, TurntablePhase::kFailed);
    EXPECT_TRUE(contains(sim.st().fault_text(), "bus-off")) << sim.st().fault_text();
}

TEST(TurntableFaultTest, ConfigErrorsNameTheKey) {
    MemoryCanNetwork net;
    auto bus = net.attach("master");
    const auto expect_bad = [&](TurntableConfig c, const char* key) {
        auto t = Turntable::create(*bus, c);
        ASSERT_FALSE(t.has_value()) << key;
        EXPECT_EQ(t.status().code(), StatusCode::kInvalidArgument);
        EXPECT_TRUE(contains(t.status().message().c_str(), key)) << t.status().message();
    };
    TurntableConfig c;
    c.node_id = 0;
    expect_bad(c, "turntable.node_id");
    c = {};
    c.node_id = 127;
    expect_bad(c, "turntable.master_node_id");
    c = {};
    c.heartbeat_timeout_ms = c.drive_heartbeat_ms;
    expect_bad(c, "turntable.heartbeat_timeout_ms");
    c = {};
    c.profile_velocity_deg_per_s = c.max_velocity_deg_per_s + 1;
    expect_bad(c, "turntable.profile_velocity_deg_per_s");
    c = {};
    c.sync_period_us = 100;
    expect_bad(c, "turntable.sync_period_us");
    EXPECT_TRUE(Turntable::create(*bus, TurntableConfig{}).has_value());
}

TEST(TurntableFaultTest, RunUntilNeedsABusThatWaits) {
    Sim sim;
    const Status s = sim.table->run_until([](const TurntableStatus&) { return false; }, 1000, "nothing");
    EXPECT_EQ(s.code(), StatusCode::kUnsupported);
}

}  // namespace
}  // namespace emask::drivers::testing
