// Turntable motion against the scripted drive: mode changes confirmed by
// 0x6061, the profile-position set-point handshake, homing, stop, quick stop.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "turntable_sim.hpp"

namespace emask::drivers::testing {
namespace {

std::vector<std::uint32_t> mode_writes(const Cia402Peer& peer) {
    std::vector<std::uint32_t> out;
    for (const auto& w : peer.sdo_writes())
        if (w.index == 0x6060) out.push_back(w.value);
    return out;
}

struct Rpdo2 {
    MonotonicUs t;
    std::uint16_t cw;
    std::int32_t target;
};

std::vector<Rpdo2> rpdo2_log(const MemoryCanNetwork& net) {
    std::vector<Rpdo2> out;
    for (const auto& e : net.log()) {
        if (e.frame.can_id != 0x301 || e.frame.len != 6) continue;
        const auto cw = static_cast<std::uint16_t>(e.frame.data[0] | (e.frame.data[1] << 8));
        const auto target = static_cast<std::int32_t>(static_cast<std::uint32_t>(e.frame.data[2]) |
                                                      (static_cast<std::uint32_t>(e.frame.data[3]) << 8) |
                                                      (static_cast<std::uint32_t>(e.frame.data[4]) << 16) |
                                                      (static_cast<std::uint32_t>(e.frame.data[5]) << 24));
        out.push_back({e.sent_us, cw, target});
    }
    return out;
}

TEST(TurntableMotionTest, ModeChangesPvPpHmAreConfirmedBy6061) {
    PeerOptions p;
    p.mode_change_syncs = 5;  // a slow drive: 0x6061 follows 50 ms after 0x6060
    p.home_position_counts = 1234;
    Sim sim(p);
    ASSERT_TRUE(sim.bring_up());
    ASSERT_TRUE(sim.enable());

    ASSERT_TRUE(sim.table->spin(30.0));
    sim.run_for(25'000);
    EXPECT_EQ(sim.st().activity, TurntableActivity::kChangingMode);  // not before 0x6061 says so
    EXPECT_NE(sim.peer.mode_display(), 3);
    ASSERT_TRUE(sim.run_until([&] { return sim.st().activity == TurntableActivity::kSpinning; }, 500'000));
    EXPECT_EQ(sim.peer.mode_display(), 3);
    EXPECT_EQ(sim.st().mode_display, 3);
    sim.run_for(1'000'000);  // 180 deg/s^2: at speed after 1/6 s
    EXPECT_NEAR(sim.st().velocity_deg_per_s, 30.0, 0.01);
    EXPECT_NEAR(deg_of(sim.peer.velocity_counts_per_s()), 30.0, 0.01);

    ASSERT_TRUE(sim.table->move_to(90.0));
    ASSERT_TRUE(sim.settle(5'000'000)) << to_string(sim.st().activity);
    ASSERT_FALSE(sim.st().faulted()) << sim.st().fault_text();
    EXPECT_EQ(sim.peer.mode_display(), 1);
    EXPECT_NEAR(deg_of(sim.peer.position_counts()), 90.0, 1e-3);
    EXPECT_NEAR(sim.st().position_deg, 90.0, 0.05);
    EXPECT_TRUE(sim.st().target_reached);

    ASSERT_TRUE(sim.table->home());
    ASSERT_TRUE(sim.run_until([&] { return sim.st().homed || sim.st().faulted(); }, 3'000'000));
    ASSERT_FALSE(sim.st().faulted()) << sim.st().fault_text();
    EXPECT_EQ(sim.peer.mode_display(), 6);
    EXPECT_EQ(sim.st().activity, TurntableActivity::kIdle);
    sim.run_for(30'000);
    EXPECT_EQ(sim.st().position_counts, 1234);
    EXPECT_EQ(sim.peer.od_u32(0x6098, 0), 37U);  // homing method written before the mode

    EXPECT_EQ(mode_writes(sim.peer), (std::vector<std::uint32_t>{3, 1, 6}));
}

TEST(TurntableMotionTest, SetPointTargetAndBit4TravelTogetherAndBit4DropsAfterAck) {
    Sim sim;
    ASSERT_TRUE(sim.bring_up());
    ASSERT_TRUE(sim.enable());
    ASSERT_TRUE(sim.table->move_to(45.0));
    ASSERT_TRUE(sim.settle(3'000'000));
    ASSERT_FALSE(sim.st().faulted()) << sim.st().fault_text();
    ASSERT_TRUE(sim.table->move_to(-30.0));
    ASSERT_TRUE(sim.settle(3'000'000));
    ASSERT_FALSE(sim.st().faulted()) << sim.st().fault_text();

    const auto& sp = sim.peer.set_points();
    ASSERT_EQ(sp.size(), 2U);
    EXPECT_EQ(sp[0].target_counts, static_cast<std::int32_t>(counts_of(45.0)));
    EXPECT_EQ(sp[1].target_counts, static_cast<std::int32_t>(counts_of(-30.0)));
    EXPECT_TRUE(sp[0].target_in_same_frame);
    EXPECT_TRUE(sp[1].target_in_same_frame);
    EXPECT_NEAR(deg_of(sim.peer.position_counts()), -30.0, 1e-3);

    // On the wire: every RPDO2 with bit 4 high carries the new target; bit 4
    // goes high twice (one edge per set-point) and not for long.
    const auto log = rpdo2_log(sim.net);
    int edges = 0;
    int high_cycles = 0;
    std::uint16_t prev = 0;
    for (const auto& r : log) {
        const bool high = (r.cw & 0x10) != 0;
        if (high) {
            ++high_cycles;
            EXPECT_TRUE(r.target == sp[0].target_counts || r.target == sp[1].target_counts) << r.target;
            EXPECT_EQ(r.cw & 0x0F, 0x0F);  // enabled
            EXPECT_EQ(r.cw & 0x100, 0);    // halt clear
            EXPECT_EQ(r.cw & 0x20, 0x20);  // change immediately with the set-point
        }
        if (high && !(prev & 0x10)) ++edges;
        prev = r.cw;
    }
    EXPECT_EQ(edges, 2);
    EXPECT_GE(high_cycles, 2);
    EXPECT_LE(high_cycles, 6);  // dropped as soon as bit 12 acknowledged
    EXPECT_EQ(log.back().cw & 0x10, 0);
}

TEST(TurntableMotionTest, WaitsWhenTheDriveShowsSetPointAckRightAfterEnable) {
    PeerOptions p;
    p.initial_mode = 1;              // already in PP
    p.ack_visible_after_enable = 8;  // bit 12 lingers for 8 SYNCs after enabling
    Sim sim(p);
    ASSERT_TRUE(sim.bring_up());
    ASSERT_TRUE(sim.table->enable());
    ASSERT_TRUE(sim.run_until([&] { return sim.st().enabled; }, 1'000'000));
    ASSERT_TRUE(sim.table->move_to(20.0));
    ASSERT_TRUE(sim.settle(3'000'000));
    ASSERT_FALSE(sim.st().faulted()) << sim.st().fault_text();
    ASSERT_EQ(sim.peer.set_points().size(), 1U);
    EXPECT_NEAR(deg_of(sim.peer.position_counts()), 20.0, 1e-3);
}

TEST(TurntableMotionTest, HomingErrorFaults) {
    PeerOptions p;
    p.homing_fails = true;
    Sim sim(p);
    ASSERT_TRUE(sim.bring_up());
    ASSERT_TRUE(sim.enable());
    ASSERT_TRUE(sim.table->home());
    ASSERT_TRUE(sim.run_until([&] { return sim.st().faulted(); }, 3'000'000));
    EXPECT_EQ(sim.st().fault, TurntableFault::kHomingError);
    EXPECT_FALSE(sim.st().homed);
    EXPECT_NE(std::string(sim.st().fault_text()).find("homing error"), std::string::npos)
        << sim.st().fault_text();
}

TEST(TurntableMotionTest, StopRampsToStandstillAndStaysEnabled) {
    Sim sim;
    ASSERT_TRUE(sim.bring_up());
    ASSERT_TRUE(sim.enable());
    ASSERT_TRUE(sim.table->spin(-45.0));
    sim.run_for(800'000);
    EXPECT_NEAR(sim.st().velocity_deg_per_s, -45.0, 0.01);
    ASSERT_TRUE(sim.table->stop());
    EXPECT_EQ(sim.st().activity, TurntableActivity::kStopping);
    ASSERT_TRUE(sim.settle(1'000'000));
    EXPECT_LT(std::fabs(sim.st().velocity_deg_per_s), 0.2);
    EXPECT_EQ(sim.peer.power(), ds::PowerState::kOperationEnabled);
    EXPECT_FALSE(sim.st().faulted());
}

TEST(TurntableMotionTest, QuickStopThenResume) {
    Sim sim;
    ASSERT_TRUE(sim.bring_up());
    ASSERT_TRUE(sim.enable());
    ASSERT_TRUE(sim.table->spin(60.0));
    sim.run_for(600'000);
    ASSERT_TRUE(sim.table->quick_stop());
    sim.run_for(30'000);
    EXPECT_EQ(sim.peer.power(), ds::PowerState::kQuickStopActive);
    ASSERT_TRUE(sim.settle(2'000'000));
    EXPECT_LT(std::fabs(deg_of(sim.peer.velocity_counts_per_s())), 0.2);
    EXPECT_FALSE(sim.st().faulted());
    ASSERT_TRUE(sim.enable());  // out through switch on disabled, back to enabled
    EXPECT_EQ(sim.peer.power(), ds::PowerState::kOperationEnabled);
}

TEST(TurntableMotionTest, CommandsCheckLimitsStateAndSupportedModes) {
    PeerOptions p;
    p.supported_modes = 0x01;  // PP only
    Sim sim(p);
    ASSERT_TRUE(sim.bring_up());
    EXPECT_EQ(sim.table->spin(10).code(), StatusCode::kBadState);  // not enabled
    EXPECT_EQ(sim.table->stop().code(), StatusCode::kBadState);
    ASSERT_TRUE(sim.enable());
    const Status over = sim.table->spin(500.0);
    EXPECT_EQ(over.code(), StatusCode::kInvalidArgument);
    EXPECT_NE(over.message().find("max_velocity_deg_per_s"), std::string::npos) << over.message();
    EXPECT_EQ(sim.table->spin(10).code(), StatusCode::kUnsupported);
    EXPECT_EQ(sim.table->home().code(), StatusCode::kUnsupported);
    EXPECT_EQ(sim.table->move_to(1e12).code(), StatusCode::kInvalidArgument);
    EXPECT_TRUE(sim.table->move_to(10.0));
}

TEST(TurntableMotionTest, ModeThatNeverConfirmsTimesOut) {
    PeerOptions p;
    p.mode_change_syncs = -1;  // accepts 0x6060, 0x6061 never follows
    TurntableConfig c = fast_config();
    c.mode_timeout_ms = 300;
    Sim sim(p, c);
    ASSERT_TRUE(sim.bring_up());
    ASSERT_TRUE(sim.enable());
    const MonotonicUs t0 = sim.now();
    ASSERT_TRUE(sim.table->spin(10.0));
    ASSERT_TRUE(sim.run_until([&] { return sim.st().faulted(); }, 2'000'000));
    EXPECT_EQ(sim.st().fault, TurntableFault::kModeTimeout);
    EXPECT_GE(sim.st().fault_us - t0, 300'000U);
    EXPECT_LE(sim.st().fault_us - t0, 300'000U + 30'000U);  // write ack + a cycle or two
}

}  // namespace
}  // namespace emask::drivers::testing
