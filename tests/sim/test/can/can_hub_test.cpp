// The simcan bus hub against real simcan backends (docs/sim/can.md).
#include "emask/sim/can_hub.hpp"

#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/socket.h>

#include <array>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "emask/drivers/can_bus.hpp"
#include "emask/drivers/sim_socket.hpp"
#include "emask/protocol/sim/can_wire.hpp"

namespace emask::sim {
namespace {

using drivers::CanBus;
using drivers::CanRx;
using drivers::monotonic_now_us;
using drivers::MonotonicUs;
using drivers::StatusCode;

constexpr std::int64_t kWaitUs = 1'000'000;  // every wait in these tests is bounded by this

CanFrame frame(std::uint32_t id, std::initializer_list<std::uint8_t> data) {
    auto f = drivers::make_can_frame(id, std::vector<std::uint8_t>(data));
    EXPECT_TRUE(f.has_value());
    return f.has_value() ? *f : CanFrame{};
}

CanFrame numbered(std::uint32_t i) {
    return frame(0x181, {static_cast<std::uint8_t>(i), static_cast<std::uint8_t>(i >> 8)});
}
std::uint32_t number_of(const CanFrame& f) { return f.data[0] | (f.data[1] << 8); }

class CanHubTest : public ::testing::Test {
protected:
    void SetUp() override {
        std::string tmpl = (std::filesystem::temp_directory_path() / "emask-can-XXXXXX").string();
        ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
        dir_ = tmpl;
        options_.path = dir_ + "/can.sock";
    }
    void TearDown() override {
        hub_.reset();
        std::filesystem::remove_all(dir_);
    }

    void start(std::vector<std::shared_ptr<CanNode>> nodes = {}) {
        auto hub = CanHub::start(world_, options_, std::move(nodes));
        ASSERT_TRUE(hub.has_value()) << hub.status().message();
        hub_ = std::move(*hub);
    }

    std::unique_ptr<CanBus> open_peer() {
        const std::uint64_t before = hub_->stats().peers_accepted;
        auto bus = drivers::open_can_bus("simcan:" + options_.path, "test.can");
        EXPECT_TRUE(bus.has_value()) << bus.status().message();
        if (!bus.has_value()) return nullptr;
        // The Welcome comes from the accept thread; wait until the bus thread
        // has the connection too, or it would miss the first frames.
        wait_until([&] { return hub_->stats().peers_accepted > before; });
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
        return std::move(*bus);
    }

    template <typename Pred>
    static bool wait_until(Pred pred) {
        const MonotonicUs end = monotonic_now_us() + kWaitUs;
        while (!pred()) {
            if (monotonic_now_us() > end) return false;
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
        return true;
    }

    World world_{42};
    CanHubOptions options_;
    std::string dir_;
    std::unique_ptr<CanHub> hub_;
};

TEST_F(CanHubTest, BroadcastsToEveryOtherParticipant) {
    start();
    auto a = open_peer();
    auto b = open_peer();
    auto c = open_peer();
    ASSERT_TRUE(a && b && c);
    EXPECT_EQ(hub_->stats().peers_connected, 3u);

    ASSERT_TRUE(a->send(frame(0x123, {0xDE, 0xAD})));
    for (CanBus* rx : {b.get(), c.get()}) {
        auto got = rx->receive(kWaitUs);
        ASSERT_TRUE(got.has_value()) << got.status().message();
        EXPECT_EQ(got->frame, frame(0x123, {0xDE, 0xAD}));
        EXPECT_FALSE(got->own);
    }
    // Without receive_own the sender does not see it; nobody sees it twice.
    EXPECT_EQ(a->receive(50'000).status().code(), StatusCode::kTimeout);
    EXPECT_EQ(b->receive(20'000).status().code(), StatusCode::kTimeout);
    EXPECT_EQ(hub_->stats().frames_sent, 1u);
    EXPECT_EQ(hub_->stats().frames_delivered, 2u);
    EXPECT_EQ(a->stats().frames_sent, 1u);
    EXPECT_EQ(b->stats().frames_received, 1u);
}

TEST_F(CanHubTest, OwnEchoCarriesTheSameBusTimestamp) {
    start();
    auto a = open_peer();
    auto b = open_peer();
    ASSERT_TRUE(a && b);
    ASSERT_TRUE(a->set_receive_own(true));
    const MonotonicUs t0 = monotonic_now_us();
    ASSERT_TRUE(a->send(frame(0x080, {})));
    auto echo = a->receive(kWaitUs);
    auto other = b->receive(kWaitUs);
    ASSERT_TRUE(echo.has_value()) << echo.status().message();
    ASSERT_TRUE(other.has_value()) << other.status().message();
    EXPECT_TRUE(echo->own);
    EXPECT_FALSE(other->own);
    EXPECT_EQ(echo->frame, other->frame);
    EXPECT_EQ(echo->timestamp_us, other->timestamp_us);
    EXPECT_GE(echo->timestamp_us, t0);
    EXPECT_LE(echo->timestamp_us, monotonic_now_us());
}

TEST_F(CanHubTest, KeepsOrderWithMonotonicTimestampsCloseToSendTime) {
    start();
    auto a = open_peer();
    auto b = open_peer();
    ASSERT_TRUE(a && b);
    MonotonicUs last_ts = 0;
    MonotonicUs worst_latency_us = 0;
    for (std::uint32_t i = 0; i < 300; ++i) {
        const MonotonicUs sent = monotonic_now_us();
        ASSERT_TRUE(a->send(numbered(i)));
        auto got = b->receive(kWaitUs);
        const MonotonicUs received = monotonic_now_us();
        ASSERT_TRUE(got.has_value()) << "frame " << i << ": " << got.status().message();
        EXPECT_EQ(number_of(got->frame), i);
        EXPECT_GE(got->timestamp_us, sent) << "frame " << i;
        EXPECT_LE(got->timestamp_us, received) << "frame " << i;
        EXPECT_GE(got->timestamp_us, last_ts) << "frame " << i;
        last_ts = got->timestamp_us;
        worst_latency_us = std::max(worst_latency_us, got->timestamp_us - sent);
    }
    RecordProperty("worst_send_to_bus_us", static_cast<int>(worst_latency_us));
    // Bursts keep order too: 100 frames in a row, then read them all.
    for (std::uint32_t i = 0; i < 100; ++i) ASSERT_TRUE(a->send(numbered(1000 + i)));
    for (std::uint32_t i = 0; i < 100; ++i) {
        auto got = b->receive(kWaitUs);
        ASSERT_TRUE(got.has_value()) << got.status().message();
        EXPECT_EQ(number_of(got->frame), 1000 + i);
        EXPECT_GE(got->timestamp_us, last_ts);
        last_ts = got->timestamp_us;
    }
    EXPECT_EQ(b->stats().rx_dropped, 0u);
}

// Sends `count` numbered frames from a, reading b as it goes; returns the
// numbers b received.
std::vector<std::uint32_t> send_and_collect(CanBus& a, CanBus& b, std::uint32_t count) {
    std::vector<std::uint32_t> got;
    for (std::uint32_t i = 0; i < count; ++i) {
        EXPECT_TRUE(a.send(numbered(i)));
        if (i % 32 == 31) {  // drain in batches, well inside the socket buffer
            while (auto rx = b.receive(2'000)) got.push_back(number_of(rx->frame));
        }
    }
    while (auto rx = b.receive(50'000)) got.push_back(number_of(rx->frame));
    return got;
}

TEST_F(CanHubTest, DropNoneDeliversEveryFrame) {
    start();
    auto a = open_peer();
    auto b = open_peer();
    ASSERT_TRUE(a && b);
    world_.faults.can_drop_pct = 0.0;
    const auto got = send_and_collect(*a, *b, 500);
    ASSERT_EQ(got.size(), 500u);
    for (std::uint32_t i = 0; i < 500; ++i) EXPECT_EQ(got[i], i);
    EXPECT_EQ(hub_->stats().frames_lost, 0u);
}

TEST_F(CanHubTest, DropAllLosesEveryFrameButTheSendersEcho) {
    start();
    auto a = open_peer();
    auto b = open_peer();
    ASSERT_TRUE(a && b);
    ASSERT_TRUE(a->set_receive_own(true));
    world_.faults.can_drop_pct = 100.0;
    for (std::uint32_t i = 0; i < 50; ++i) ASSERT_TRUE(a->send(numbered(i)));
    for (std::uint32_t i = 0; i < 50; ++i) {
        auto echo = a->receive(kWaitUs);
        ASSERT_TRUE(echo.has_value()) << echo.status().message();
        EXPECT_TRUE(echo->own);
        EXPECT_EQ(number_of(echo->frame), i);
    }
    EXPECT_EQ(b->receive(100'000).status().code(), StatusCode::kTimeout);
    EXPECT_EQ(hub_->stats().frames_lost, 50u);
    EXPECT_EQ(hub_->stats().frames_delivered, 0u);
}

TEST_F(CanHubTest, DropHalfLosesAboutHalfPerFrameForEveryone) {
    start();
    auto a = open_peer();
    auto b = open_peer();
    auto c = open_peer();
    ASSERT_TRUE(a && b && c);
    world_.faults.can_drop_pct = 50.0;
    constexpr std::uint32_t kCount = 1000;
    std::vector<std::uint32_t> at_b, at_c;
    for (std::uint32_t i = 0; i < kCount; ++i) {
        ASSERT_TRUE(a->send(numbered(i)));
        if (i % 32 == 31 || i + 1 == kCount) {
            while (auto rx = b->receive(i + 1 == kCount ? 50'000 : 2'000))
                at_b.push_back(number_of(rx->frame));
            while (auto rx = c->receive(i + 1 == kCount ? 50'000 : 2'000))
                at_c.push_back(number_of(rx->frame));
        }
    }
    // Binomial(1000, 0.5): sd 15.8; ±100 is over 6 sd.
    EXPECT_GE(at_b.size(), 400u);
    EXPECT_LE(at_b.size(), 600u);
    // One draw per frame: both receivers lose the same frames.
    EXPECT_EQ(at_b, at_c);
    EXPECT_TRUE(std::is_sorted(at_b.begin(), at_b.end()));
    EXPECT_EQ(hub_->stats().frames_lost + at_b.size(), kCount);
}

TEST_F(CanHubTest, DelayAddsLatencyAndKeepsOrder) {
    start();
    auto a = open_peer();
    auto b = open_peer();
    ASSERT_TRUE(a && b);
    world_.faults.can_delay_ms = 30;
    const MonotonicUs t0 = monotonic_now_us();
    ASSERT_TRUE(a->send(numbered(0)));
    auto got = b->receive(kWaitUs);
    const MonotonicUs t1 = monotonic_now_us();
    ASSERT_TRUE(got.has_value()) << got.status().message();
    EXPECT_GE(t1 - t0, 30'000u);
    EXPECT_LE(t1 - t0, 30'000u + 50'000u);
    EXPECT_GE(got->timestamp_us, t0 + 30'000);
    EXPECT_LE(got->timestamp_us, t1);

    // Frames sent under a long delay still come before those sent after it shrank.
    for (std::uint32_t i = 1; i <= 5; ++i) ASSERT_TRUE(a->send(numbered(i)));
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    world_.faults.can_delay_ms = 0;
    for (std::uint32_t i = 6; i <= 10; ++i) ASSERT_TRUE(a->send(numbered(i)));
    for (std::uint32_t i = 1; i <= 10; ++i) {
        auto rx = b->receive(kWaitUs);
        ASSERT_TRUE(rx.has_value()) << rx.status().message();
        EXPECT_EQ(number_of(rx->frame), i);
    }
}

TEST_F(CanHubTest, GarbagePeerIsDisconnectedWhileOthersContinue) {
    start();
    auto a = open_peer();
    auto b = open_peer();
    ASSERT_TRUE(a && b);

    struct Case {
        std::vector<std::uint8_t> bytes;
        const char* reason;
    };
    std::array<std::uint8_t, 32> flagged{};
    flagged[24] = 1;  // a participant claiming an own echo
    std::array<std::uint8_t, 32> long_dlc{};
    long_dlc[4] = 9;
    const std::vector<Case> cases{
        {{1, 2, 3, 4, 5, 6, 7}, "CanRecord at byte 0: wrong-length"},
        {std::vector<std::uint8_t>(100, 0), "(a CAN record is 32 bytes)"},
        {{long_dlc.begin(), long_dlc.end()}, "CanRecord.frame.len"},
        {{flagged.begin(), flagged.end()}, "must write 0"},
    };
    std::uint64_t expected_garbage = 0;
    for (const Case& c : cases) {
        auto raw = drivers::connect_sim_socket(options_.path, protocol::sim::SimService::kCan,
                                               protocol::sim::SimRole::kPeer, "garbage peer");
        ASSERT_TRUE(raw.has_value()) << raw.status().message();
        ASSERT_TRUE(drivers::send_sim_record(raw->get(), c.bytes, 100));
        std::array<std::uint8_t, 64> buf{};
        auto end = drivers::receive_sim_record(raw->get(), buf, 1000);
        ASSERT_FALSE(end.has_value());
        EXPECT_EQ(end.status().code(), StatusCode::kDisconnected) << c.reason;
        ++expected_garbage;
        ASSERT_TRUE(wait_until([&] { return hub_->stats().peers_dropped_for_garbage == expected_garbage; }));
        EXPECT_NE(hub_->last_garbage_reason().find(c.reason), std::string::npos)
            << hub_->last_garbage_reason();

        ASSERT_TRUE(a->send(frame(0x701, {0x05})));
        auto got = b->receive(kWaitUs);
        ASSERT_TRUE(got.has_value()) << got.status().message();
        EXPECT_EQ(got->frame, frame(0x701, {0x05}));
    }
    ASSERT_TRUE(wait_until([&] { return hub_->stats().peers_connected == 2; }));
}

TEST_F(CanHubTest, SlowPeerLosesFramesAloneAndIsTold) {
    options_.peer_send_buffer_bytes = 4096;  // a few records of room
    start();
    auto a = open_peer();
    auto fast = open_peer();
    auto slow = open_peer();
    ASSERT_TRUE(a && fast && slow);
    // The small buffer applies to every connection, so the fast peer reads
    // each frame at once, and the sender reads (and so discards) its echoes;
    // the slow one reads nothing.
    for (std::uint32_t i = 0; i < 400; ++i) {
        ASSERT_TRUE(a->send(numbered(i)));
        auto rx = fast->receive(kWaitUs);
        ASSERT_TRUE(rx.has_value()) << "frame " << i << ": " << rx.status().message();
        EXPECT_EQ(number_of(rx->frame), i);  // the bus kept running for the reader that keeps up
        EXPECT_EQ(a->receive(0).status().code(), StatusCode::kTimeout);
    }
    // The slow peer reads what fit, in order.
    std::vector<std::uint32_t> at_slow;
    while (auto rx = slow->receive(20'000)) at_slow.push_back(number_of(rx->frame));
    EXPECT_GE(at_slow.size(), 1u);
    EXPECT_LE(at_slow.size(), 100u);
    EXPECT_TRUE(std::is_sorted(at_slow.begin(), at_slow.end()));
    // rx_dropped rides on each record: the next frame tells it every loss so far.
    ASSERT_TRUE(a->send(numbered(999)));
    auto last = slow->receive(kWaitUs);
    ASSERT_TRUE(last.has_value()) << last.status().message();
    EXPECT_EQ(number_of(last->frame), 999u);
    EXPECT_EQ(slow->stats().rx_dropped + at_slow.size(), 400u);
    EXPECT_EQ(hub_->stats().rx_overflows, slow->stats().rx_dropped);
    EXPECT_EQ(fast->stats().rx_dropped, 0u);
    EXPECT_EQ(a->stats().rx_dropped, 0u);
    RecordProperty("slow_peer_buffered_records", static_cast<int>(at_slow.size()));
}

class RecordingNode : public CanNode {
public:
    void attach(CanSend send) override { send_ = std::move(send); }
    void on_frame(const CanFrame& f, MonotonicUs t_us) override {
        frames.push_back({f, t_us});
        if (f.can_id == 0x601) {  // answer like an SDO server would
            CanFrame reply = f;
            reply.can_id = 0x581;
            send_(reply);
        }
    }
    void tick(MonotonicUs now_us) override {
        ++ticks;
        if (last_tick_us != 0 && now_us < last_tick_us) backwards = true;
        last_tick_us = now_us;
        if (send_on_tick) {
            send_on_tick = false;
            send_(frame(0x701, {0x7F}));
        }
    }

    CanSend send_;
    std::vector<std::pair<CanFrame, MonotonicUs>> frames;  // bus thread only, read after the hub stops
    std::atomic<int> ticks{0};
    std::atomic<bool> send_on_tick{false};
    MonotonicUs last_tick_us = 0;
    bool backwards = false;
};

TEST_F(CanHubTest, InProcessNodeReceivesSendsAndTicks) {
    auto node = std::make_shared<RecordingNode>();
    start({node});
    auto a = open_peer();
    ASSERT_TRUE(a);
    ASSERT_TRUE(a->set_receive_own(true));

    const MonotonicUs t0 = monotonic_now_us();
    ASSERT_TRUE(a->send(frame(0x601, {0x40, 0x41, 0x60, 0x00})));
    auto echo = a->receive(kWaitUs);
    ASSERT_TRUE(echo.has_value() && echo->own);
    auto reply = a->receive(kWaitUs);
    ASSERT_TRUE(reply.has_value()) << reply.status().message();
    EXPECT_EQ(reply->frame, frame(0x581, {0x40, 0x41, 0x60, 0x00}));
    EXPECT_FALSE(reply->own);
    EXPECT_GE(reply->timestamp_us, echo->timestamp_us);

    node->send_on_tick = true;
    auto heartbeat = a->receive(kWaitUs);
    ASSERT_TRUE(heartbeat.has_value()) << heartbeat.status().message();
    EXPECT_EQ(heartbeat->frame, frame(0x701, {0x7F}));

    // About one tick per millisecond: not starved, and not a busy loop.
    const int ticks_before = node->ticks.load();
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    const int ticks = node->ticks.load() - ticks_before;
    EXPECT_GE(ticks, 50);
    EXPECT_LE(ticks, 260);

    hub_.reset();  // joins the bus thread: the node's records are ours now
    ASSERT_GE(node->frames.size(), 1u);
    EXPECT_EQ(node->frames[0].first, frame(0x601, {0x40, 0x41, 0x60, 0x00}));
    EXPECT_EQ(node->frames[0].second, echo->timestamp_us);
    EXPECT_GE(node->frames[0].second, t0);
    EXPECT_EQ(node->frames.size(), 1u);  // its own frames do not come back to it
    EXPECT_FALSE(node->backwards);
}

TEST_F(CanHubTest, WritesACandumpLog) {
    options_.log_path = dir_ + "/can.log";
    start();
    auto a = open_peer();
    auto b = open_peer();
    ASSERT_TRUE(a && b);
    const MonotonicUs t0 = monotonic_now_us();
    // Each frame is received before the next is sent, so the bus order is this one.
    ASSERT_TRUE(a->send(frame(0x123, {0xDE, 0xAD, 0xBE, 0xEF})));
    ASSERT_TRUE(b->receive(kWaitUs).has_value());
    ASSERT_TRUE(b->send(frame(drivers::kCanEffFlag | 0x1F334455, {0x11, 0x22})));
    ASSERT_TRUE(a->receive(kWaitUs).has_value());
    CanFrame remote{};
    remote.can_id = drivers::kCanRtrFlag | 0x123;
    ASSERT_TRUE(a->send(remote));
    ASSERT_TRUE(b->receive(kWaitUs).has_value());
    const MonotonicUs t1 = monotonic_now_us();
    world_.faults.can_drop_pct = 100.0;  // lost frames are not on the bus: not logged
    ASSERT_TRUE(a->send(frame(0x7FF, {})));
    EXPECT_TRUE(wait_until([&] { return hub_->stats().frames_lost == 1; }));
    hub_.reset();

    std::ifstream in(options_.log_path);
    std::vector<std::string> lines;
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    ASSERT_EQ(lines.size(), 3u);
    const std::regex re(R"(^\((\d+)\.(\d{6})\) simcan (\S+)$)");
    const std::array<const char*, 3> expected{"123#DEADBEEF", "1F334455#1122", "123#R"};
    for (std::size_t i = 0; i < lines.size(); ++i) {
        std::smatch m;
        ASSERT_TRUE(std::regex_match(lines[i], m, re)) << lines[i];
        const MonotonicUs t = std::stoull(m[1]) * 1'000'000 + std::stoull(m[2]);
        EXPECT_GE(t, t0) << lines[i];
        EXPECT_LE(t, t1) << lines[i];
        EXPECT_EQ(m[3].str(), std::string(expected[i]));
    }
}

TEST_F(CanHubTest, ParticipantsSeeTheBusGoAway) {
    start();
    auto a = open_peer();
    ASSERT_TRUE(a);
    const auto endpoints = hub_->endpoints();
    ASSERT_EQ(endpoints.size(), 1u);
    EXPECT_EQ(endpoints[0], (std::pair<std::string, std::string>{"can", options_.path}));
    hub_.reset();
    EXPECT_FALSE(std::filesystem::exists(options_.path));
    auto rx = a->receive(kWaitUs);
    ASSERT_FALSE(rx.has_value());
    EXPECT_EQ(rx.status().code(), StatusCode::kDisconnected);
    EXPECT_NE(rx.status().message().find(options_.path), std::string::npos) << rx.status().message();
    EXPECT_EQ(a->send(frame(0x123, {})).code(), StatusCode::kDisconnected);
}

TEST_F(CanHubTest, RefusesParticipantsBeyondTheLimitAndBadOptions) {
    options_.max_peers = 1;
    start();
    auto a = open_peer();
    ASSERT_TRUE(a);
    auto b = drivers::open_can_bus("simcan:" + options_.path, "test.can");
    ASSERT_FALSE(b.has_value());
    EXPECT_EQ(b.status().code(), StatusCode::kProtocol);
    EXPECT_NE(b.status().message().find("max_peers"), std::string::npos) << b.status().message();

    // A second hub on the same path is refused, naming it.
    CanHubOptions same = options_;
    auto second = CanHub::start(world_, same);
    ASSERT_FALSE(second.has_value());
    EXPECT_EQ(second.status().code(), StatusCode::kBusy);
    EXPECT_NE(second.status().message().find(options_.path), std::string::npos);

    CanHubOptions no_path;
    EXPECT_EQ(CanHub::start(world_, no_path).status().code(), StatusCode::kInvalidArgument);
    CanHubOptions bad_log;
    bad_log.path = dir_ + "/other.sock";
    bad_log.log_path = dir_ + "/no/such/dir/can.log";
    auto logged = CanHub::start(world_, bad_log);
    ASSERT_FALSE(logged.has_value());
    EXPECT_NE(logged.status().message().find(bad_log.log_path), std::string::npos);
}

}  // namespace
}  // namespace emask::sim
