// CanBusPort (can_bus_port.hpp): in-process CanNodes on a bus opened with
// the firmware's own CAN drivers. Here the bus is a simcan hub (the only CAN
// bus this machine has); inside the kernel-in-the-loop guest the same port
// runs on socketcan:vcan0 (tests/kernel). Label hil: Unix sockets.
#include "emask/sim/can_bus_port.hpp"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <thread>

#include "emask/drivers/can_bus.hpp"
#include "emask/sim/can_hub.hpp"

namespace emask::sim {
namespace {

using namespace std::chrono_literals;

// Answers 0x123 with 0x321 carrying the same data plus one; counts ticks.
class AnsweringNode final : public CanNode {
public:
    void attach(CanSend send) override { send_ = std::move(send); }
    void on_frame(const CanFrame& frame, drivers::MonotonicUs t_us) override {
        ++frames;
        last_t_us = t_us;
        if (frame.can_id != 0x123) return;
        CanFrame answer = frame;
        answer.can_id = 0x321;
        answer.data[0] = static_cast<std::uint8_t>(frame.data[0] + 1);
        send_(answer);
    }
    void tick(drivers::MonotonicUs) override { ++ticks; }
    std::atomic<int> frames{0}, ticks{0};
    std::atomic<drivers::MonotonicUs> last_t_us{0};

private:
    CanSend send_;
};

class CanBusPortTest : public ::testing::Test {
protected:
    void SetUp() override {
        std::string tmpl = (std::filesystem::temp_directory_path() / "emask-port-XXXXXX").string();
        ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
        dir_ = tmpl;
        CanHubOptions o;
        o.path = dir_ + "/can.sock";
        auto hub = CanHub::start(world_, o);
        ASSERT_TRUE(hub) << hub.status().message();
        hub_ = std::move(*hub);
        url_ = "simcan:" + o.path;
    }
    void TearDown() override {
        hub_.reset();
        std::filesystem::remove_all(dir_);
    }
    World world_{1};
    std::string dir_, url_;
    std::unique_ptr<CanHub> hub_;
};

TEST_F(CanBusPortTest, ANodeOnThePortAnswersAPeerThroughTheRealDriver) {
    auto node = std::make_shared<AnsweringNode>();
    auto port = CanBusPort::start({url_, "can.bus"}, {node});
    ASSERT_TRUE(port) << port.status().message();
    auto peer = drivers::open_can_bus(url_, "test.peer");
    ASSERT_TRUE(peer) << peer.status().message();
    // Both ends connected to the hub before the first frame.
    for (int i = 0; i < 200 && hub_->stats().peers_connected < 2; ++i) std::this_thread::sleep_for(5ms);
    ASSERT_EQ(hub_->stats().peers_connected, 2U);

    for (std::uint8_t n = 0; n < 20; ++n) {
        auto f = drivers::make_can_frame(0x123, std::array<std::uint8_t, 2>{n, 0xAB});
        ASSERT_TRUE(f);
        ASSERT_TRUE((*peer)->send(*f));
        bool answered = false;
        for (int tries = 0; tries < 10 && !answered; ++tries) {
            auto rx = (*peer)->receive(500'000);
            ASSERT_TRUE(rx) << "no answer to " << int(n) << ": " << rx.status().message();
            if (rx->own) continue;  // the hub's echo of our own frame
            ASSERT_EQ(rx->frame.can_id, 0x321U);
            EXPECT_EQ(rx->frame.data[0], n + 1);
            EXPECT_EQ(rx->frame.data[1], 0xAB);
            answered = true;
        }
        ASSERT_TRUE(answered) << int(n);
    }
    EXPECT_EQ(node->frames.load(), 20);  // its own answers never come back to it
    EXPECT_GT(node->last_t_us.load(), 0U);
    const auto stats = (*port)->stats();
    EXPECT_EQ(stats.frames_received, 20U);
    EXPECT_EQ(stats.frames_sent, 20U);
    EXPECT_EQ(stats.send_failures, 0U);
    // Ticked at least every millisecond while idle.
    const int before = node->ticks.load();
    std::this_thread::sleep_for(100ms);
    EXPECT_GE(node->ticks.load() - before, 50);
    EXPECT_EQ((*port)->endpoints().front().second, url_);
}

TEST_F(CanBusPortTest, StartRefusesNoNodesANullNodeAndABusThatIsNotThere) {
    auto none = CanBusPort::start({url_, "can.bus"}, {});
    ASSERT_FALSE(none);
    EXPECT_EQ(none.status().code(), drivers::StatusCode::kInvalidArgument);
    auto null = CanBusPort::start({url_, "can.bus"}, {nullptr});
    ASSERT_FALSE(null);
    EXPECT_EQ(null.status().code(), drivers::StatusCode::kInvalidArgument);
    auto absent = CanBusPort::start({"socketcan:nosuchcan0", "can.bus"}, {std::make_shared<AnsweringNode>()});
    ASSERT_FALSE(absent);
    EXPECT_NE(absent.status().message().find("nosuchcan0"), std::string::npos) << absent.status().message();
    auto scheme = CanBusPort::start({"bogus:x", "can.bus"}, {std::make_shared<AnsweringNode>()});
    ASSERT_FALSE(scheme);
    EXPECT_EQ(scheme.status().code(), drivers::StatusCode::kInvalidArgument) << scheme.status().message();
}

}  // namespace
}  // namespace emask::sim
