// LightController end to end: a real libmodbus slave serving the protocol
// register map (LightSim), over loopback TCP and over a pty in RTU mode.
#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>

#include "emask/drivers/clock.hpp"
#include "emask/drivers/light_controller.hpp"
#include "emask/protocol/modbus/values.hpp"
#include "light_sim.hpp"

namespace emask::drivers {
namespace {

namespace pm = protocol::modbus;
using testing::LightSim;

bool mentions(const std::string& message, const std::string& text) {
    return message.find(text) != std::string::npos;
}

void sleep_ms(int ms) { std::this_thread::sleep_for(std::chrono::milliseconds(ms)); }

double elapsed_ms(MonotonicUs since) { return static_cast<double>(monotonic_now_us() - since) / 1000.0; }

LightControllerOptions fast_options() {
    LightControllerOptions o;
    o.timeout_ms = 100;
    o.attempts = 2;
    o.backoff_initial_ms = 10;
    o.backoff_max_ms = 40;
    o.fault_after_failures = 3;
    o.watchdog_timeout_ms = 1000;
    return o;
}

std::unique_ptr<LightController> start(LightSim& sim, const LightControllerOptions& options = fast_options(),
                                       const ModbusLinkOptions& link_options = {}) {
    auto link = open_modbus_link(sim.url(), "light.modbus", link_options);
    EXPECT_TRUE(link) << link.status().message();
    if (!link) return nullptr;
    auto lc = LightController::start(std::move(*link), options);
    EXPECT_TRUE(lc) << lc.status().message();
    if (!lc) return nullptr;
    return std::move(*lc);
}

TEST(LightController, StartConfiguresTheWatchdogAndFeedsItOnce) {
    auto sim = LightSim::tcp();
    // Left there by an earlier master: writing 1 again would not count as a feed.
    sim->server().set_holding(static_cast<std::uint16_t>(sim->map().watchdog_feed), 1);
    LightControllerOptions options = fast_options();
    options.watchdog_timeout_ms = 500;
    auto lc = start(*sim, options);
    ASSERT_TRUE(lc);
    EXPECT_EQ(sim->settings().watchdog_timeout_ms, 500);
    ASSERT_EQ(sim->feed_times().size(), 1U);
    EXPECT_NE(sim->feed_values().at(0), 1) << "the first feed must change the register";
    EXPECT_EQ(lc->feed_period_ms(), 500U / 3U);
    EXPECT_FALSE(lc->fault());
    EXPECT_EQ(lc->counters().watchdog_feeds, 1U);
}

TEST(LightController, SetsEveryChannelSettingAndReadsItBack) {
    auto sim = LightSim::tcp();
    auto lc = start(*sim);
    ASSERT_TRUE(lc);
    ASSERT_TRUE(lc->set_intensity(LightChannel::kCoax, 400));
    ASSERT_TRUE(lc->set_enabled(LightChannel::kCoax, true));
    // 250000 us needs both registers of the u32.
    ASSERT_TRUE(lc->set_strobe(LightChannel::kPhoto, pm::StrobeMode::kTriggeredPulse, 250'000));
    ASSERT_TRUE(lc->set_intensity(LightChannel::kLine, 1000));
    ASSERT_TRUE(lc->set_strobe(LightChannel::kLine, pm::StrobeMode::kGated, 1));

    const pm::ControllerSettings on_device = sim->settings();
    EXPECT_TRUE(on_device.channel(LightChannel::kCoax).enabled);
    EXPECT_EQ(on_device.channel(LightChannel::kCoax).intensity_permille, 400);
    EXPECT_FALSE(on_device.channel(LightChannel::kPhoto).enabled) << "strobe settings must not switch it on";
    EXPECT_EQ(on_device.channel(LightChannel::kPhoto).strobe_mode, pm::StrobeMode::kTriggeredPulse);
    EXPECT_EQ(on_device.channel(LightChannel::kPhoto).strobe_width_us, 250'000U);
    EXPECT_EQ(on_device.channel(LightChannel::kLine).intensity_permille, 1000);
    EXPECT_EQ(on_device.channel(LightChannel::kLine).strobe_mode, pm::StrobeMode::kGated);
    EXPECT_EQ(on_device.channel(LightChannel::kLine).strobe_width_us, 1U);

    auto st = lc->status();
    ASSERT_TRUE(st) << st.status().message();
    EXPECT_EQ(st->settings, on_device);
    EXPECT_TRUE(st->channel(LightChannel::kCoax).enabled);

    ASSERT_TRUE(lc->set_enabled(LightChannel::kCoax, false));
    EXPECT_FALSE(sim->settings().channel(LightChannel::kCoax).enabled);
    EXPECT_EQ(sim->settings().channel(LightChannel::kCoax).intensity_permille, 400)
        << "disable keeps intensity";
    ASSERT_TRUE(lc->set_enabled(LightChannel::kPhoto, true));
    ASSERT_TRUE(lc->set_enabled(LightChannel::kLine, true));
    ASSERT_TRUE(lc->all_off());
    for (pm::LightChannel c : pm::kAllLightChannels) EXPECT_FALSE(sim->settings().channel(c).enabled);
}

TEST(LightController, StatusDecodesTemperaturesFaultsAndCounters) {
    auto sim = LightSim::tcp();
    auto lc = start(*sim);
    ASSERT_TRUE(lc);
    pm::ControllerStatus status;
    status.firmware = {2, 7};
    status.channel(LightChannel::kCoax).temperature_0p1c = -125;
    status.channel(LightChannel::kPhoto).temperature_0p1c = 853;
    status.channel(LightChannel::kPhoto).faults.over_temperature = true;
    status.channel(LightChannel::kPhoto).faults.led_open = true;
    status.device_faults.watchdog_expired = true;
    status.device_faults.unknown_bits = 0x0100;
    sim->set_status(status);

    auto st = lc->status();
    ASSERT_TRUE(st) << st.status().message();
    EXPECT_DOUBLE_EQ(st->temperature_c(LightChannel::kCoax), -12.5);
    EXPECT_DOUBLE_EQ(st->temperature_c(LightChannel::kPhoto), 85.3);
    EXPECT_DOUBLE_EQ(st->temperature_c(LightChannel::kLine), 25.0);
    EXPECT_TRUE(st->controller.channel(LightChannel::kPhoto).faults.over_temperature);
    EXPECT_TRUE(st->controller.channel(LightChannel::kPhoto).faults.led_open);
    EXPECT_FALSE(st->controller.channel(LightChannel::kPhoto).faults.led_short);
    EXPECT_FALSE(st->controller.channel(LightChannel::kCoax).faults.any());
    EXPECT_TRUE(st->controller.device_faults.watchdog_expired);
    EXPECT_EQ(st->controller.device_faults.unknown_bits, 0x0100);
    EXPECT_EQ(st->controller.firmware, (pm::FirmwareVersion{2, 7}));
    EXPECT_TRUE(st->any_fault_bit());
    EXPECT_GE(st->comms.requests, 5U);  // start-up + 3 status reads
    EXPECT_EQ(st->comms.retries + st->comms.timeouts + st->comms.crc_errors + st->comms.exceptions, 0U);
    EXPECT_FALSE(st->fault);

    status = pm::ControllerStatus{};
    sim->set_status(status);
    auto clean = lc->status();
    ASSERT_TRUE(clean);
    EXPECT_FALSE(clean->any_fault_bit());
}

TEST(LightController, BrokenTemperatureSensorIsANamedProtocolError) {
    auto sim = LightSim::tcp();
    auto lc = start(*sim);
    ASSERT_TRUE(lc);
    sim->server().set_input(sim->map().channel(LightChannel::kLine).temperature_0p1c, 0x8000);
    auto st = lc->status();
    ASSERT_FALSE(st);
    EXPECT_EQ(st.status().code(), StatusCode::kProtocol);
    EXPECT_TRUE(mentions(st.status().message(), "line.temperature_0p1c")) << st.status().message();
    EXPECT_FALSE(lc->fault()) << "the controller answered: not a comms fault";
}

TEST(LightController, RefusesOutOfRangeValuesWithoutSending) {
    auto sim = LightSim::tcp();
    auto lc = start(*sim);
    ASSERT_TRUE(lc);
    const std::uint64_t before = sim->server().requests_received();
    Status st = lc->set_intensity(LightChannel::kPhoto, 1001);
    EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
    EXPECT_TRUE(mentions(st.message(), "photo")) << st.message();
    EXPECT_TRUE(mentions(st.message(), "0..1000")) << st.message();
    EXPECT_EQ(lc->set_strobe(LightChannel::kCoax, pm::StrobeMode::kTriggeredPulse, 0).code(),
              StatusCode::kInvalidArgument);
    EXPECT_EQ(lc->set_strobe(LightChannel::kCoax, pm::StrobeMode::kTriggeredPulse, 1'000'001).code(),
              StatusCode::kInvalidArgument);
    EXPECT_EQ(lc->set_strobe(LightChannel::kCoax, static_cast<pm::StrobeMode>(7), 100).code(),
              StatusCode::kInvalidArgument);
    pm::ChannelSettings bad;
    bad.max_duty_permille = 1200;
    st = lc->set_channel(LightChannel::kLine, bad);
    EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
    EXPECT_TRUE(mentions(st.message(), "line.max_duty_permille")) << st.message();
    EXPECT_EQ(sim->server().requests_received(), before);
    // The edges are accepted.
    EXPECT_TRUE(lc->set_intensity(LightChannel::kPhoto, 1000));
    EXPECT_TRUE(lc->set_intensity(LightChannel::kPhoto, 0));
    EXPECT_TRUE(lc->set_strobe(LightChannel::kCoax, pm::StrobeMode::kTriggeredPulse, 1'000'000));
}

TEST(LightController, ExceptionResponsesAreNamedAndNotRetried) {
    auto sim = LightSim::tcp();
    auto lc = start(*sim);
    ASSERT_TRUE(lc);
    // The controller refuses every write to coax (as if it were locked out).
    const std::uint32_t coax_intensity = sim->map().channel(LightChannel::kCoax).intensity_permille;
    sim->server().set_validator([coax_intensity](const testing::ServerRequest& req) -> std::uint8_t {
        return req.is_write() && req.address <= coax_intensity && coax_intensity < req.address + req.count
                   ? 3
                   : 0;
    });
    for (int i = 0; i < 4; ++i) {
        Status st = lc->set_intensity(LightChannel::kCoax, 500);
        ASSERT_FALSE(st);
        EXPECT_EQ(st.code(), StatusCode::kProtocol);
        EXPECT_TRUE(mentions(st.message(), "illegal data value (exception 3)")) << st.message();
    }
    EXPECT_EQ(lc->counters().retries, 0U);
    EXPECT_EQ(lc->counters().exceptions, 4U);
    EXPECT_FALSE(lc->fault()) << "exceptions are answers, not a lost controller";
}

TEST(LightController, RegisterMapMismatchIsAnIllegalAddress) {
    auto sim = LightSim::tcp();
    pm::RegisterMap wrong = pm::default_map();
    wrong.channel(LightChannel::kLine).max_duty_permille = 40;  // past the controller's holding registers
    auto link = open_modbus_link(sim->url(), "light.modbus");
    ASSERT_TRUE(link);
    auto lc = LightController::start(std::move(*link), fast_options(), wrong);
    ASSERT_FALSE(lc);
    EXPECT_EQ(lc.status().code(), StatusCode::kProtocol);
    EXPECT_TRUE(mentions(lc.status().message(), "illegal data address (exception 2)"))
        << lc.status().message();
}

TEST(LightController, RetriesATransientTimeoutWithBackoff) {
    auto sim = LightSim::tcp();
    auto lc = start(*sim);
    ASSERT_TRUE(lc);
    sim->server().delay_next_replies(1, 150);  // one reply later than the 100 ms timeout
    const MonotonicUs t0 = monotonic_now_us();
    ASSERT_TRUE(lc->set_intensity(LightChannel::kPhoto, 300));
    const double took = elapsed_ms(t0);
    EXPECT_EQ(sim->settings().channel(LightChannel::kPhoto).intensity_permille, 300);
    EXPECT_EQ(lc->counters().retries, 1U);
    EXPECT_EQ(lc->counters().timeouts, 1U);
    EXPECT_FALSE(lc->fault());
    // A 100 ms timeout, then the retry once the link's late-reply window
    // (100 ms after the timeout) has passed.
    EXPECT_GE(took, 195.0);
    EXPECT_LE(took, 320.0);
}

TEST(LightController, LatchesAFaultAfterNConsecutiveFailuresAndResetsOnceItAnswers) {
    auto sim = LightSim::tcp();
    LightControllerOptions options = fast_options();
    options.timeout_ms = 80;
    ModbusLinkOptions link_options;
    link_options.tcp_timeouts_before_reconnect = 0;  // keep the connection: pure timeouts
    auto lc = start(*sim, options, link_options);
    ASSERT_TRUE(lc);
    sim->set_silent(true);
    for (int i = 1; i <= 3; ++i) {
        const MonotonicUs t0 = monotonic_now_us();
        Status st = lc->set_enabled(LightChannel::kCoax, true);
        const double took = elapsed_ms(t0);
        ASSERT_EQ(st.code(), StatusCode::kTimeout) << st.message();
        // 2 attempts x 80 ms, between them the back-off or the late-reply
        // window (80 ms), before the first one (from the 2nd operation on)
        // the window after the previous operation's timeout.
        EXPECT_GE(took, (i == 1 ? 240.0 : 320.0) - 10.0) << i;
        EXPECT_LE(took, (i == 1 ? 240.0 : 320.0) + 100.0) << i;
        EXPECT_EQ(lc->fault().has_value(), i == 3) << i;
    }
    ASSERT_TRUE(lc->fault());
    EXPECT_EQ(lc->fault()->code, StatusCode::kTimeout);
    EXPECT_EQ(lc->fault()->consecutive_failures, 3U);
    EXPECT_TRUE(mentions(lc->fault()->reason, "3 consecutive failures")) << lc->fault()->reason;
    EXPECT_TRUE(mentions(lc->fault()->reason, "no answer from " + sim->url())) << lc->fault()->reason;
    EXPECT_EQ(lc->counters().retries, 3U);
    EXPECT_EQ(lc->counters().failed_operations, 3U);

    // Latched: changes are refused at once, the watchdog is no longer fed.
    const std::uint64_t requests = sim->server().requests_received();
    const MonotonicUs t0 = monotonic_now_us();
    Status refused = lc->set_intensity(LightChannel::kCoax, 10);
    EXPECT_EQ(refused.code(), StatusCode::kBadState);
    EXPECT_TRUE(mentions(refused.message(), "reset_fault")) << refused.message();
    EXPECT_LE(elapsed_ms(t0), 30.0);
    EXPECT_EQ(lc->service(monotonic_now_us() + 10'000'000).code(), StatusCode::kBadState);
    EXPECT_EQ(sim->server().requests_received(), requests) << "nothing may be sent while latched";

    // Still dead: a reset fails and the fault stays.
    EXPECT_EQ(lc->reset_fault().code(), StatusCode::kTimeout);
    EXPECT_TRUE(lc->fault());

    // It answers again: the fault stays latched until reset.
    sim->set_silent(false);
    EXPECT_EQ(lc->set_enabled(LightChannel::kCoax, true).code(), StatusCode::kBadState);
    ASSERT_TRUE(lc->reset_fault());
    EXPECT_FALSE(lc->fault());
    ASSERT_TRUE(lc->set_enabled(LightChannel::kCoax, true));
    EXPECT_TRUE(sim->settings().channel(LightChannel::kCoax).enabled);
    EXPECT_EQ(sim->settings().watchdog_timeout_ms, 1000) << "reset configures the watchdog again";
}

TEST(LightController, FeedsTheWatchdogAtTheConfiguredPeriod) {
    auto sim = LightSim::tcp();
    LightControllerOptions options = fast_options();
    options.watchdog_timeout_ms = 300;
    options.watchdog_feed_period_ms = 100;
    auto lc = start(*sim, options);
    ASSERT_TRUE(lc);
    EXPECT_EQ(sim->settings().watchdog_timeout_ms, 300);

    // Not due yet: nothing is sent.
    ASSERT_TRUE(lc->service(monotonic_now_us()));
    EXPECT_EQ(sim->feed_times().size(), 1U);

    const MonotonicUs t0 = monotonic_now_us();
    while (elapsed_ms(t0) < 1000.0) {
        ASSERT_TRUE(lc->service(monotonic_now_us()));
        sleep_ms(2);
    }
    const auto times = sim->feed_times();
    const auto values = sim->feed_values();
    // 1 at start + one per 100 ms over 1 s (the last may fall just outside).
    ASSERT_GE(times.size(), 9U);
    EXPECT_LE(times.size(), 11U);
    for (std::size_t i = 1; i < times.size(); ++i) {
        // Never a gap the controller's 300 ms watchdog could notice, never a
        // burst. Feeds sit on a fixed grid, so a late one (scheduler hiccup)
        // is followed by a shorter gap rather than shifting every later feed.
        const double gap_ms = static_cast<double>(times[i] - times[i - 1]) / 1000.0;
        EXPECT_GE(gap_ms, 20.0) << i;
        EXPECT_LE(gap_ms, 200.0) << i;
        EXPECT_NE(values[i], values[i - 1]) << "the feed counter must change every time";
    }
    // On average exactly the period: no drift from the loop's lateness.
    const double mean_gap_ms =
        static_cast<double>(times.back() - times.front()) / 1000.0 / static_cast<double>(times.size() - 1);
    EXPECT_GE(mean_gap_ms, 97.0);
    EXPECT_LE(mean_gap_ms, 110.0);
    EXPECT_EQ(lc->counters().watchdog_feeds, times.size());
}

TEST(LightController, RejectsBadOptionsAndMaps) {
    auto sim = LightSim::tcp();
    auto try_start = [&](const LightControllerOptions& o, const pm::RegisterMap& map = pm::default_map()) {
        auto link = open_modbus_link(sim->url(), "light.modbus");
        EXPECT_TRUE(link);
        return LightController::start(std::move(*link), o, map).status();
    };
    LightControllerOptions o = fast_options();
    o.watchdog_feed_period_ms = 1000;  // not shorter than the 1000 ms timeout
    Status st = try_start(o);
    EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
    EXPECT_TRUE(mentions(st.message(), "watchdog_feed_period_ms")) << st.message();
    o = fast_options();
    o.watchdog_timeout_ms = 5;
    EXPECT_TRUE(mentions(try_start(o).message(), "watchdog_timeout_ms"));
    o = fast_options();
    o.attempts = 0;
    EXPECT_TRUE(mentions(try_start(o).message(), "attempts"));
    o = fast_options();
    o.backoff_initial_ms = 100;
    o.backoff_max_ms = 50;
    EXPECT_EQ(try_start(o).code(), StatusCode::kInvalidArgument);
    pm::RegisterMap overlap = pm::default_map();
    overlap.channel(LightChannel::kPhoto).intensity_permille =
        overlap.channel(LightChannel::kCoax).intensity_permille;
    st = try_start(fast_options(), overlap);
    EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
    EXPECT_TRUE(mentions(st.message(), "RegisterMap.photo.intensity_permille")) << st.message();
    EXPECT_EQ(sim->server().requests_received(), 0U);
}

TEST(LightController, RefusesADeviceThatIsNotAnEmaskController) {
    auto sim = LightSim::tcp();
    pm::ControllerStatus status;
    status.device_id = 0x1234;
    sim->set_status(status);
    auto link = open_modbus_link(sim->url(), "light.modbus");
    ASSERT_TRUE(link);
    auto lc = LightController::start(std::move(*link), fast_options());
    ASSERT_FALSE(lc);
    EXPECT_EQ(lc.status().code(), StatusCode::kProtocol);
    EXPECT_TRUE(mentions(lc.status().message(), "0x1234")) << lc.status().message();
    EXPECT_EQ(sim->settings().watchdog_timeout_ms, 0) << "nothing written to a foreign device";
    LightControllerOptions lenient = fast_options();
    lenient.check_device_id = false;
    EXPECT_TRUE(start(*sim, lenient));
}

TEST(LightController, SurvivesATcpControllerRebootAndReconfiguresItsWatchdog) {
    auto sim = LightSim::tcp();
    const std::uint16_t port = sim->server().port();
    LightControllerOptions options = fast_options();
    options.attempts = 4;
    options.backoff_initial_ms = 30;
    options.backoff_max_ms = 120;
    ModbusLinkOptions link_options;
    link_options.reconnect_backoff_initial_ms = 50;
    auto lc = start(*sim, options, link_options);
    ASSERT_TRUE(lc);
    ASSERT_TRUE(lc->set_intensity(LightChannel::kCoax, 250));

    sim.reset();                // power cycle: connection closed,
    sim = LightSim::tcp(port);  // back with factory defaults on the same port
    ASSERT_EQ(sim->settings().watchdog_timeout_ms, 0);

    // Retries ride over the reconnect back-off.
    ASSERT_TRUE(lc->set_enabled(LightChannel::kPhoto, true)) << lc->link().counters().disconnects;
    EXPECT_GE(lc->counters().retries, 1U);
    EXPECT_EQ(lc->counters().disconnects, 1U);
    EXPECT_EQ(lc->counters().reconnects, 1U);
    EXPECT_FALSE(lc->fault());
    // The next service() puts the watchdog back.
    ASSERT_TRUE(lc->service(monotonic_now_us()));
    EXPECT_EQ(sim->settings().watchdog_timeout_ms, 1000);
    EXPECT_EQ(sim->feed_times().size(), 1U);
}

TEST(LightControllerRtu, WorksOverAPtyAndRetriesACorruptedCrc) {
    auto sim = LightSim::rtu();
    auto lc = start(*sim);
    ASSERT_TRUE(lc);
    ASSERT_TRUE(lc->set_intensity(LightChannel::kLine, 640));
    ASSERT_TRUE(lc->set_enabled(LightChannel::kLine, true));
    sim->server().corrupt_crc_of_next_replies(1);
    auto st = lc->status();
    ASSERT_TRUE(st) << st.status().message();
    EXPECT_EQ(st->channel(LightChannel::kLine).intensity_permille, 640);
    EXPECT_TRUE(st->channel(LightChannel::kLine).enabled);
    EXPECT_EQ(st->comms.crc_errors, 1U);
    EXPECT_EQ(st->comms.retries, 1U);
    EXPECT_DOUBLE_EQ(st->temperature_c(LightChannel::kLine), 25.0);
}

}  // namespace
}  // namespace emask::drivers
