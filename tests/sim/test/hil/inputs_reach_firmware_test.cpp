// The operator's inputs reach the firmware, through a running emask-sim: the
// e-stop and the start button, pressed through the simulator's control
// socket (as a test bench would), arrive at the firmware's Gpio role layer
// (simgpio:) as edge events with the world's timestamps.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "emask/drivers/clock.hpp"
#include "emask/drivers/gpio.hpp"
#include "sim_process.hpp"

namespace emask::sim::testing {
namespace {

using drivers::GpioEdge;
using drivers::GpioRole;
using drivers::MonotonicUs;

// The sim board's wiring (boards/sim/board.toml [gpio.lines]).
drivers::GpioConfig board_gpio_config() {
    drivers::GpioConfig gc;
    gc.consumer = "emaskd";
    const auto line = [](const char* name) {
        drivers::GpioLineConfig l;
        l.line.name = name;
        return l;
    };
    gc.set(GpioRole::kEstop, line("ESTOP"));
    gc.set(GpioRole::kStartButton, line("START_BUTTON"));
    gc.set(GpioRole::kStrobe, line("STROBE"));
    gc.set(GpioRole::kLightEnable, line("LIGHT_ENABLE"));
    gc.set(GpioRole::kProjectorEnable, line("PROJECTOR_ENABLE"));
    gc.set(GpioRole::kStatusLed, line("STATUS_LED"));
    return gc;
}

double ms(MonotonicUs from, MonotonicUs to) {
    return (static_cast<double>(to) - static_cast<double>(from)) / 1000.0;
}

TEST(WorldHil, EstopAndStartButtonReachTheFirmwareAsTimedEdges) {
    auto sim = SimProcess::start(std::vector<std::string>{});
    ASSERT_TRUE(sim) << sim.status().message();
    auto url = drivers::parse_device_url("simgpio:" + sim->endpoint("gpio"), "gpio.chip");
    ASSERT_TRUE(url) << url.status().message();
    auto gpio = drivers::open_gpio(*url, board_gpio_config(), "gpio");
    ASSERT_TRUE(gpio) << gpio.status().message();
    drivers::Gpio& g = **gpio;

    auto quiet = g.wait_event(std::chrono::milliseconds(50));
    ASSERT_FALSE(quiet) << "an edge before anything was pressed";
    EXPECT_EQ(quiet.status().code(), drivers::StatusCode::kTimeout);
    auto released = g.get(GpioRole::kEstop);
    ASSERT_TRUE(released) << released.status().message();
    EXPECT_FALSE(*released);

    // E-stop pressed.
    const MonotonicUs t0 = drivers::monotonic_now_us();
    ASSERT_TRUE(sim->ctl("fault gpio.estop on"));
    auto ev = g.wait_event(std::chrono::milliseconds(1000));
    const MonotonicUs t1 = drivers::monotonic_now_us();
    ASSERT_TRUE(ev) << ev.status().message();
    EXPECT_EQ(ev->role, GpioRole::kEstop);
    EXPECT_EQ(ev->edge, GpioEdge::kRising);
    EXPECT_FALSE(ev->after_loss);
    // Stamped when the world's level changed: after we asked, before we heard.
    EXPECT_GE(ev->timestamp_us, t0);
    EXPECT_LE(ev->timestamp_us, t1);
    // The whole path (control socket, world, simgpio event, epoll) on a
    // loaded 2-core box: tens of ms at worst.
    EXPECT_LT(ms(t0, t1), 250.0);
    auto pressed = g.get(GpioRole::kEstop);
    ASSERT_TRUE(pressed) << pressed.status().message();
    EXPECT_TRUE(*pressed);
    const double estop_ms = ms(t0, t1);

    ASSERT_TRUE(sim->ctl("fault gpio.estop off"));
    auto off = g.wait_event(std::chrono::milliseconds(1000));
    ASSERT_TRUE(off) << off.status().message();
    EXPECT_EQ(off->role, GpioRole::kEstop);
    EXPECT_EQ(off->edge, GpioEdge::kFalling);

    // Start button: a 100 ms press, ended by the world's timer.
    const MonotonicUs b0 = drivers::monotonic_now_us();
    ASSERT_TRUE(sim->ctl("fault gpio.button press"));
    auto down = g.wait_event(std::chrono::milliseconds(1000));
    const MonotonicUs b1 = drivers::monotonic_now_us();
    ASSERT_TRUE(down) << down.status().message();
    EXPECT_EQ(down->role, GpioRole::kStartButton);
    EXPECT_EQ(down->edge, GpioEdge::kRising);
    EXPECT_GE(down->timestamp_us, b0);
    EXPECT_LE(down->timestamp_us, b1);
    auto up = g.wait_event(std::chrono::milliseconds(1000));
    const MonotonicUs b2 = drivers::monotonic_now_us();
    ASSERT_TRUE(up) << up.status().message();
    EXPECT_EQ(up->role, GpioRole::kStartButton);
    EXPECT_EQ(up->edge, GpioEdge::kFalling);
    EXPECT_LE(up->timestamp_us, b2);
    // The press lasts 100 ms; emask-sim runs the world's timers every few
    // milliseconds, so the release is a little late, never early.
    const double held_ms = ms(down->timestamp_us, up->timestamp_us);
    EXPECT_GE(held_ms, 100.0);
    EXPECT_LT(held_ms, 150.0);
    EXPECT_EQ(g.stats().suspected_lost, 0U);
    EXPECT_EQ(g.stats().queue_overflows, 0U);
    std::printf(
        "e-stop reached the firmware %.2f ms after the ctl command (edge stamped %.2f ms after it); "
        "button held %.2f ms\n",
        estop_ms, ms(t0, ev->timestamp_us), held_ms);
}

}  // namespace
}  // namespace emask::sim::testing
