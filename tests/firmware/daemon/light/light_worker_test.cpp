// The light worker end to end: its own thread driving the unmodified
// LightController over Modbus TCP on loopback against the simulator's
// virtual light controller (in-process, with its World and faults).
#include <gtest/gtest.h>
#include <poll.h>

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "daemon/light/light_worker.hpp"
#include "emask/drivers/clock.hpp"
#include "emask/drivers/modbus_link.hpp"
#include "emask/protocol/hid/status.hpp"
#include "emask/sim/virtual_light.hpp"
#include "emask/sim/world.hpp"

namespace emask::firmware::daemon {
namespace {

namespace pm = protocol::modbus;
namespace fault = protocol::hid::fault;
using drivers::monotonic_now_us;
using drivers::MonotonicUs;
using drivers::StatusCode;
using pm::LightChannel;
using Kind = LightEvent::Kind;

constexpr std::chrono::milliseconds kStatusPeriod{50};
constexpr std::chrono::milliseconds kReconnectPeriod{100};

bool mentions(const std::string& text, const std::string& part) {
    return text.find(part) != std::string::npos;
}

double ms_since(MonotonicUs t0) { return static_cast<double>(monotonic_now_us() - t0) / 1000.0; }

pm::ChannelSettings on_at(std::uint16_t permille) {
    pm::ChannelSettings s;
    s.enabled = true;
    s.intensity_permille = permille;
    return s;
}

class LightWorkerTest : public ::testing::Test {
protected:
    void TearDown() override {
        worker_.reset();
        light_.reset();
    }

    void start_light(std::uint16_t port = 0) {
        sim::VirtualLightOptions o;
        o.rtu_enabled = false;
        o.print_rtu_path = false;
        o.tcp_port = port;
        auto light = sim::VirtualLight::start(world_, o);
        ASSERT_TRUE(light) << light.status().message();
        light_ = std::move(*light);
        port_ = light_->tcp_port();
    }
    std::string url() const { return "tcp:127.0.0.1:" + std::to_string(port_) + ":1"; }

    // Short timeouts, so every fault and recovery fits in well under a second.
    BoardModbusConfig config() const {
        BoardModbusConfig c;
        c.url = url();
        auto link = drivers::parse_modbus_url(c.url, "modbus.link");
        EXPECT_TRUE(link) << link.status().message();
        if (link) c.link = *link;
        c.options.connect_timeout_ms = 200;
        c.options.reconnect_backoff_initial_ms = 10;
        c.options.reconnect_backoff_max_ms = 50;
        c.light.timeout_ms = 50;
        c.light.attempts = 1;
        c.light.fault_after_failures = 2;
        c.light.watchdog_timeout_ms = 300;
        return c;
    }
    static LightWorkerOptions fast() {
        LightWorkerOptions o;
        o.status_period = kStatusPeriod;
        o.reconnect_period = kReconnectPeriod;
        return o;
    }
    void start_worker(const BoardModbusConfig& c) { worker_ = LightWorker::start(c, fast()); }

    // Pops events until one satisfies `match` (returned) or `limit_ms` passes;
    // the others are kept in seen_.
    std::optional<LightEvent> wait_for(const std::function<bool(const LightEvent&)>& match, int limit_ms) {
        const MonotonicUs end = monotonic_now_us() + static_cast<MonotonicUs>(limit_ms) * 1000U;
        LightEvent e;
        while (true) {
            while (worker_->pop_event(e)) {
                if (match(e)) return e;
                seen_.push_back(e);
            }
            const MonotonicUs now = monotonic_now_us();
            if (now >= end) return std::nullopt;
            pollfd p{worker_->event_fd(), POLLIN, 0};
            ::poll(&p, 1, static_cast<int>((end - now) / 1000U) + 1);
        }
    }
    std::optional<LightEvent> wait_health(const std::function<bool(const LightHealth&)>& match,
                                          int limit_ms) {
        return wait_for(
            [&](const LightEvent& e) { return e.kind == Kind::kHealthChanged && match(e.health); }, limit_ms);
    }
    std::optional<LightEvent> wait_done(std::uint64_t ticket, int limit_ms) {
        return wait_for(
            [&](const LightEvent& e) { return e.kind == Kind::kRequestDone && e.ticket == ticket; },
            limit_ms);
    }
    void come_up_healthy() {
        auto up = wait_health([](const LightHealth& h) { return h.healthy(); }, 1000);
        ASSERT_TRUE(up) << "never healthy: " << worker_->health().reason;
    }

    sim::World world_{42};
    std::unique_ptr<sim::VirtualLight> light_;
    std::uint16_t port_ = 0;
    std::unique_ptr<LightWorker> worker_;
    std::vector<LightEvent> seen_;
};

TEST_F(LightWorkerTest, ComesUpHealthy) {
    start_light();
    const MonotonicUs t0 = monotonic_now_us();
    start_worker(config());
    EXPECT_LE(ms_since(t0), 100.0) << "start() returns at once";
    auto up = wait_health([](const LightHealth& h) { return h.healthy(); }, 1000);
    ASSERT_TRUE(up) << worker_->health().reason;
    EXPECT_LE(ms_since(t0), 500.0);
    const LightHealth& h = up->health;
    EXPECT_EQ(h.fault_bits(), 0U);
    EXPECT_EQ(h.reason, "");
    EXPECT_GE(h.max_temperature_c, 24.0);
    EXPECT_LE(h.max_temperature_c, 26.0);
    EXPECT_EQ(h.settings.watchdog_timeout_ms, 300) << "the controller's watchdog was configured";
    EXPECT_GE(h.comms.requests, 4U);
    EXPECT_LE(h.comms.requests, 20U);
    EXPECT_EQ(h.comms.timeouts, 0U);
    EXPECT_GT(h.updated_us, t0);
    EXPECT_TRUE(seen_.empty()) << "the first event is the healthy one";
    EXPECT_EQ(worker_->events_dropped(), 0U);
}

TEST_F(LightWorkerTest, ApplyIsDoneAndReadBack) {
    start_light();
    start_worker(config());
    come_up_healthy();
    pm::ChannelSettings photo;
    photo.enabled = true;
    photo.intensity_permille = 400;
    photo.strobe_mode = pm::StrobeMode::kTriggeredPulse;
    photo.strobe_width_us = 250'000;
    photo.max_duty_permille = 300;
    const auto ticket = worker_->apply(LightChannel::kPhoto, photo);
    ASSERT_TRUE(ticket);
    auto done = wait_done(*ticket, 500);
    ASSERT_TRUE(done);
    EXPECT_EQ(done->code, StatusCode::kOk) << done->message;
    EXPECT_EQ(done->message, "");
    const MonotonicUs done_us = monotonic_now_us();

    const sim::LightChannelTruth truth = world_.light.get(LightChannel::kPhoto);
    EXPECT_TRUE(truth.enabled);
    EXPECT_EQ(truth.intensity_permille, 400);
    EXPECT_EQ(truth.strobe_width_us, 250'000U);
    EXPECT_EQ(truth.max_duty_permille, 300);

    // The next status poll reads it back into the health snapshot.
    const MonotonicUs end = done_us + 500'000;
    while (worker_->health().updated_us < done_us && monotonic_now_us() < end) {
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    const LightHealth h = worker_->health();
    ASSERT_GE(h.updated_us, done_us) << "no status poll within 500 ms";
    EXPECT_EQ(h.settings.channel(LightChannel::kPhoto), photo);
    EXPECT_FALSE(h.settings.channel(LightChannel::kCoax).enabled);
}

TEST_F(LightWorkerTest, ApplyOutOfRangeIsRefusedNamingTheField) {
    start_light();
    start_worker(config());
    come_up_healthy();
    const auto ticket = worker_->apply(LightChannel::kLine, on_at(1001));
    ASSERT_TRUE(ticket);
    auto done = wait_done(*ticket, 500);
    ASSERT_TRUE(done);
    EXPECT_EQ(done->code, StatusCode::kInvalidArgument);
    EXPECT_TRUE(mentions(done->message, "line.intensity_permille")) << done->message;
    EXPECT_FALSE(world_.light.get(LightChannel::kLine).enabled);
    EXPECT_TRUE(worker_->health().healthy()) << "a refused value is no controller fault";
}

TEST_F(LightWorkerTest, AllOffDiscardsQueuedAppliesAndSwitchesEverythingOff) {
    start_light();
    BoardModbusConfig c = config();
    c.light.timeout_ms = 100;
    c.light.fault_after_failures = 10;  // a stalled worker, not a comms fault
    c.options.tcp_timeouts_before_reconnect = 0;
    start_worker(c);
    come_up_healthy();
    const auto coax = worker_->apply(LightChannel::kCoax, on_at(500));
    ASSERT_TRUE(coax);
    auto coax_done = wait_done(*coax, 500);
    ASSERT_TRUE(coax_done);
    ASSERT_EQ(coax_done->code, StatusCode::kOk) << coax_done->message;
    ASSERT_TRUE(world_.light.get(LightChannel::kCoax).enabled);

    // Stall the worker inside an exchange that times out, queue applies
    // behind it, then all_off.
    world_.faults.modbus_timeout = true;
    const auto first = worker_->apply(LightChannel::kLine, on_at(100));
    ASSERT_TRUE(first);
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    std::vector<std::uint64_t> queued;
    for (std::uint16_t i = 0; i < 4; ++i) {
        const auto t = worker_->apply(LightChannel::kPhoto, on_at(static_cast<std::uint16_t>(200 + i)));
        ASSERT_TRUE(t);
        queued.push_back(*t);
    }
    const auto off = worker_->all_off();
    ASSERT_TRUE(off);
    world_.faults.modbus_timeout = false;

    auto off_done = wait_done(*off, 1000);
    ASSERT_TRUE(off_done) << "all_off never done";
    EXPECT_EQ(off_done->code, StatusCode::kOk) << off_done->message;
    int discarded = 0;
    for (const LightEvent& e : seen_) {
        if (e.kind != Kind::kRequestDone) continue;
        if (e.ticket == *first) {
            EXPECT_TRUE(e.code == StatusCode::kTimeout || e.code == StatusCode::kBadState) << e.message;
            continue;
        }
        for (const std::uint64_t q : queued) {
            if (e.ticket != q) continue;
            ++discarded;
            EXPECT_EQ(e.code, StatusCode::kBadState);
            EXPECT_TRUE(mentions(e.message, "discarded by all_off")) << e.message;
        }
    }
    EXPECT_EQ(discarded, 4) << "every queued apply answered before the all_off, as discarded";
    for (const LightChannel ch : pm::kAllLightChannels) {
        EXPECT_FALSE(world_.light.get(ch).enabled) << pm::to_string(ch);
    }
    EXPECT_NE(world_.light.get(LightChannel::kPhoto).intensity_permille, 203) << "no discarded apply ran";
    EXPECT_EQ(world_.light.get(LightChannel::kPhoto).intensity_permille, 0);
}

TEST_F(LightWorkerTest, OvertempIsReportedAndClears) {
    start_light();
    start_worker(config());
    come_up_healthy();
    world_.faults.light_overtemp = true;
    const MonotonicUs t0 = monotonic_now_us();
    auto hot = wait_health([](const LightHealth& h) { return h.overtemp; }, 1000);
    ASSERT_TRUE(hot) << "no overtemp event";
    EXPECT_LE(ms_since(t0), 2.0 * static_cast<double>(kStatusPeriod.count()) + 80.0);
    EXPECT_EQ(hot->health.fault_bits(), fault::kLightOvertemp);
    EXPECT_TRUE(hot->health.connected);
    EXPECT_TRUE(mentions(hot->health.reason, url())) << hot->health.reason;
    EXPECT_TRUE(mentions(hot->health.reason, "coax over-temperature")) << hot->health.reason;

    world_.faults.light_overtemp = false;
    const MonotonicUs t1 = monotonic_now_us();
    auto cool = wait_health([](const LightHealth& h) { return h.healthy(); }, 1000);
    ASSERT_TRUE(cool) << "overtemp never cleared";
    EXPECT_LE(ms_since(t1), 2.0 * static_cast<double>(kStatusPeriod.count()) + 80.0);
    EXPECT_EQ(cool->health.fault_bits(), 0U);
    EXPECT_EQ(cool->health.reason, "");
}

TEST_F(LightWorkerTest, SilentControllerIsACommsFaultAndRecovers) {
    start_light();
    start_worker(config());
    come_up_healthy();
    world_.faults.modbus_timeout = true;
    const MonotonicUs t0 = monotonic_now_us();
    auto lost = wait_health([](const LightHealth& h) { return h.comms_fault; }, 1500);
    ASSERT_TRUE(lost) << "no comms fault; " << worker_->health().reason;
    // Two failed operations of 50 ms each latch it.
    EXPECT_GE(ms_since(t0), 95.0);
    EXPECT_LE(ms_since(t0), 1000.0);
    EXPECT_EQ(lost->health.fault_bits(), fault::kLightTimeout);
    EXPECT_FALSE(lost->health.connected);
    EXPECT_TRUE(mentions(lost->health.reason, url())) << lost->health.reason;
    EXPECT_GE(lost->health.comms.timeouts, 2U);

    // Requests fail fast instead of waiting for the silent controller.
    // (The answer is queued before apply() returns: no waiting at all.)
    const auto ticket = worker_->apply(LightChannel::kCoax, on_at(100));
    ASSERT_TRUE(ticket);
    auto refused = wait_done(*ticket, 0);
    ASSERT_TRUE(refused) << "not answered at once";
    EXPECT_EQ(refused->code, StatusCode::kBadState);
    EXPECT_TRUE(mentions(refused->message, url())) << refused->message;

    world_.faults.modbus_timeout = false;
    const MonotonicUs t2 = monotonic_now_us();
    auto back = wait_health([](const LightHealth& h) { return h.healthy(); }, 1500);
    ASSERT_TRUE(back) << "never recovered: " << worker_->health().reason;
    EXPECT_LE(ms_since(t2), 3.0 * static_cast<double>(kReconnectPeriod.count()) + 200.0);
    EXPECT_EQ(back->health.fault_bits(), 0U);
    const auto again = worker_->apply(LightChannel::kCoax, on_at(100));
    ASSERT_TRUE(again);
    auto ok = wait_done(*again, 500);
    ASSERT_TRUE(ok);
    EXPECT_EQ(ok->code, StatusCode::kOk) << ok->message;
    EXPECT_TRUE(world_.light.get(LightChannel::kCoax).enabled);
}

TEST_F(LightWorkerTest, FeedsTheWatchdogAndSwitchesOffWhenDestroyed) {
    start_light();
    BoardModbusConfig c = config();
    c.light.watchdog_timeout_ms = 150;
    start_worker(c);
    come_up_healthy();
    const auto ticket = worker_->apply(LightChannel::kCoax, on_at(600));
    ASSERT_TRUE(ticket);
    auto done = wait_done(*ticket, 500);
    ASSERT_TRUE(done);
    ASSERT_EQ(done->code, StatusCode::kOk) << done->message;

    // More than three watchdog timeouts: only regular feeds keep it on.
    const MonotonicUs end = monotonic_now_us() + 500'000;
    int samples = 0;
    while (monotonic_now_us() < end) {
        ASSERT_TRUE(world_.light.get(LightChannel::kCoax).enabled)
            << "switched off after " << samples << " ms";
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        ++samples;
    }
    EXPECT_EQ(light_->counters().watchdog_expiries, 0U);
    EXPECT_TRUE(worker_->health().healthy()) << worker_->health().reason;
    // One feed per 50 ms period (timeout / 3) over ~550 ms, give or take
    // the snapshot's age: neither starved nor flooding the bus.
    EXPECT_GE(worker_->health().comms.watchdog_feeds, 7U);
    EXPECT_LE(worker_->health().comms.watchdog_feeds, 16U);

    const MonotonicUs t0 = monotonic_now_us();
    worker_.reset();
    EXPECT_LE(ms_since(t0), 300.0) << "stopping waits for nothing but the all-off";
    EXPECT_FALSE(world_.light.get(LightChannel::kCoax).enabled);
    EXPECT_EQ(light_->counters().watchdog_expiries, 0U) << "switched off by the destructor, not the watchdog";
}

TEST_F(LightWorkerTest, AbsentControllerIsACommsFaultUntilItAppears) {
    start_light();
    const std::uint16_t port = port_;
    light_.reset();  // nothing listens on `port` now
    start_worker(config());
    auto absent = wait_health([](const LightHealth& h) { return h.comms_fault; }, 1000);
    ASSERT_TRUE(absent) << "no comms fault with nothing listening";
    EXPECT_EQ(absent->health.fault_bits(), fault::kLightTimeout);
    EXPECT_TRUE(mentions(absent->health.reason, url())) << absent->health.reason;
    const auto ticket = worker_->apply(LightChannel::kCoax, on_at(100));
    ASSERT_TRUE(ticket);
    auto refused = wait_done(*ticket, 0);
    ASSERT_TRUE(refused) << "not answered at once";
    EXPECT_EQ(refused->code, StatusCode::kBadState);

    start_light(port);
    const MonotonicUs t0 = monotonic_now_us();
    auto up = wait_health([](const LightHealth& h) { return h.healthy(); }, 1000);
    ASSERT_TRUE(up) << "never came up: " << worker_->health().reason;
    EXPECT_LE(ms_since(t0), static_cast<double>(kReconnectPeriod.count()) + 100.0);
}

}  // namespace
}  // namespace emask::firmware::daemon
