// A turntable master and a scripted CiA 402 drive on one in-memory bus, on
// simulated time: step() advances the clock by step_us and services both.
#pragma once

#include <gtest/gtest.h>

#include <memory>

#include "cia402_peer.hpp"
#include "emask/drivers/can_bus_memory.hpp"
#include "emask/drivers/turntable.hpp"

namespace emask::drivers::testing {

inline TurntableConfig fast_config() {
    TurntableConfig c;
    c.node_id = 1;
    c.master_node_id = 127;
    c.sync_period_us = 10'000;
    c.acceleration_deg_per_s2 = 180;
    c.profile_velocity_deg_per_s = 90;
    c.max_velocity_deg_per_s = 120;
    c.homing_speed_deg_per_s = 10;
    return c;
}

struct Sim {
    explicit Sim(const PeerOptions& peer_options = {}, const TurntableConfig& config = fast_config())
        : net(1'000'000), bus(net.attach("master")), peer(net, peer_options) {
        auto created = Turntable::create(*bus, config);
        EXPECT_TRUE(created.has_value()) << (created ? "" : created.status().message());
        if (created) table = std::move(created).value();
    }

    MonotonicUs now() const { return net.now_us(); }
    const TurntableStatus& st() const { return table->status(); }

    void step() {
        net.advance_us(step_us);
        peer.service();
        (void)table->service();
    }
    template <typename Pred>
    bool run_until(Pred pred, MonotonicUs max_us) {
        const MonotonicUs end = now() + max_us;
        while (now() < end) {
            step();
            if (pred()) return true;
        }
        return false;
    }
    void run_for(MonotonicUs us) {
        const MonotonicUs end = now() + us;
        while (now() < end) step();
    }
    bool bring_up(MonotonicUs max_us = 3'000'000) {
        if (!table->start()) return false;
        return run_until([&] { return st().phase == TurntablePhase::kRunning; }, max_us);
    }
    bool enable(MonotonicUs max_us = 2'000'000) {
        if (!table->enable()) return false;
        return run_until([&] { return st().enabled && st().activity == TurntableActivity::kIdle; }, max_us);
    }
    bool settle(MonotonicUs max_us) {
        return run_until([&] { return st().activity == TurntableActivity::kIdle || st().faulted(); }, max_us);
    }

    MemoryCanNetwork net;
    std::unique_ptr<MemoryCanBus> bus;
    Cia402Peer peer;
    std::unique_ptr<Turntable> table;
    MonotonicUs step_us = 100;
};

inline double deg_of(double counts, std::uint32_t counts_per_turn = 1U << 20) {
    return counts * 360.0 / counts_per_turn;
}
inline double counts_of(double deg, std::uint32_t counts_per_turn = 1U << 20) {
    return deg * counts_per_turn / 360.0;
}

}  // namespace emask::drivers::testing
