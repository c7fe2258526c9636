// The virtual light controller against real Modbus masters: the firmware's
// own ModbusLink / LightController (libmodbus) over the pty (through the
// --modbus-rtu-link symlink, as the firmware opens it) and over loopback TCP,
// and Debian's mbpoll over both.
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <thread>

#include "emask/drivers/clock.hpp"
#include "emask/drivers/light_controller.hpp"
#include "emask/drivers/modbus_link.hpp"
#include "emask/protocol/modbus/values.hpp"
#include "emask/sim/virtual_light.hpp"

namespace emask::sim {
namespace {

namespace pm = protocol::modbus;
using drivers::ModbusErrorKind;
using drivers::monotonic_now_us;
using drivers::MonotonicUs;
using drivers::StatusCode;

constexpr std::uint32_t kTimeoutMs = 100;

bool mentions(const std::string& message, const std::string& text) {
    return message.find(text) != std::string::npos;
}

double ms_between(MonotonicUs a, MonotonicUs b) {
    return (static_cast<double>(b) - static_cast<double>(a)) / 1000.0;
}

// Polls `done` every millisecond for at most `limit_ms`; returns when it held
// (0 if never).
MonotonicUs wait_until(const std::function<bool()>& done, int limit_ms) {
    const MonotonicUs end = monotonic_now_us() + static_cast<MonotonicUs>(limit_ms) * 1000U;
    while (monotonic_now_us() < end) {
        if (done()) return monotonic_now_us();
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return 0;
}

enum class Transport { kRtu, kTcp };

class VirtualLightTest : public ::testing::TestWithParam<Transport> {
protected:
    void SetUp() override {
        std::string tmpl = "/tmp/emask-light-XXXXXX";
        ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
        dir_ = tmpl;
    }
    void TearDown() override {
        light_.reset();
        std::error_code ec;
        std::filesystem::remove_all(dir_, ec);
    }

    VirtualLightOptions options() const {
        VirtualLightOptions o;
        o.rtu_link_path = dir_ + "/light-tty";
        o.rtu_path_file = dir_ + "/light-tty.path";
        o.print_rtu_path = false;
        return o;
    }
    void start(const VirtualLightOptions& o) {
        auto light = VirtualLight::start(world_, o);
        ASSERT_TRUE(light) << light.status().message();
        light_ = std::move(*light);
    }
    std::string url() const {
        if (GetParam() == Transport::kRtu) return "rtu:" + dir_ + "/light-tty:115200:8N1:1";
        return "tcp:127.0.0.1:" + std::to_string(light_->tcp_port()) + ":1";
    }
    std::unique_ptr<drivers::ModbusLink> link() {
        drivers::ModbusLinkOptions lo;
        lo.tcp_timeouts_before_reconnect = 0;  // pure timeouts in the fault tests
        auto l = drivers::open_modbus_link(url(), "light.modbus", lo);
        EXPECT_TRUE(l) << l.status().message();
        return l ? std::move(*l) : nullptr;
    }
    std::unique_ptr<drivers::LightController> controller(drivers::LightControllerOptions o) {
        auto l = link();
        if (!l) return nullptr;
        auto lc = drivers::LightController::start(std::move(l), o);
        EXPECT_TRUE(lc) << lc.status().message();
        return lc ? std::move(*lc) : nullptr;
    }

    World world_{42};
    std::string dir_;
    std::unique_ptr<VirtualLight> light_;
};

drivers::LightControllerOptions quick_controller() {
    drivers::LightControllerOptions o;
    o.timeout_ms = kTimeoutMs;
    o.attempts = 1;
    o.manage_watchdog = false;  // the tests feed (or starve) it themselves
    return o;
}

TEST_P(VirtualLightTest, IdentifiesSetsChannelsAndReadsThemBack) {
    start(options());
    auto lc = controller(quick_controller());  // checks the device id 0x4C43
    ASSERT_TRUE(lc);
    pm::ChannelSettings photo;
    photo.enabled = true;
    photo.intensity_permille = 400;
    photo.strobe_mode = pm::StrobeMode::kTriggeredPulse;
    photo.strobe_width_us = 250'000;  // needs both words of the u32
    photo.max_duty_permille = 300;
    ASSERT_TRUE(lc->set_channel(LightChannel::kPhoto, photo));
    ASSERT_TRUE(lc->set_intensity(LightChannel::kLine, 1000));

    auto st = lc->status();
    ASSERT_TRUE(st) << st.status().message();
    EXPECT_EQ(st->channel(LightChannel::kPhoto), photo);
    EXPECT_FALSE(st->channel(LightChannel::kLine).enabled);
    EXPECT_EQ(st->channel(LightChannel::kLine).intensity_permille, 1000);
    EXPECT_EQ(st->controller.device_id, 0x4C43);
    EXPECT_EQ(st->controller.firmware, (pm::FirmwareVersion{1, 0}));
    EXPECT_FALSE(st->controller.device_faults.any());
    EXPECT_DOUBLE_EQ(st->temperature_c(LightChannel::kPhoto), 25.0);

    const LightChannelTruth truth = world_.light.get(LightChannel::kPhoto);
    EXPECT_TRUE(truth.enabled);
    EXPECT_TRUE(truth.output_on);
    EXPECT_EQ(truth.intensity_permille, 400);
    EXPECT_EQ(truth.strobe_mode, pm::StrobeMode::kTriggeredPulse);
    EXPECT_EQ(truth.strobe_width_us, 250'000U);
    EXPECT_EQ(truth.max_duty_permille, 300);
    EXPECT_FALSE(world_.light.get(LightChannel::kLine).output_on) << "intensity without enable";
    EXPECT_GE(light_->counters().replies, 4U);
}

TEST_P(VirtualLightTest, RefusesWritesAndReadsLikeTheDevice) {
    start(options());
    auto l = link();
    ASSERT_TRUE(l);
    EXPECT_FALSE(l->write_register(2, 1001, kTimeoutMs));  // coax intensity > 1000
    EXPECT_EQ(l->last_error().exception_code, 3);
    EXPECT_FALSE(l->write_register(17, 0, kTimeoutMs));  // no such holding register
    EXPECT_EQ(l->last_error().exception_code, 2);
    EXPECT_FALSE(l->write_register(4, 0, kTimeoutMs));  // half of coax.strobe_width_us
    EXPECT_EQ(l->last_error().exception_code, 2);
    std::array<std::uint16_t, 10> ten{};
    EXPECT_FALSE(l->read_input_registers(0, ten, kTimeoutMs));  // one past device faults
    EXPECT_EQ(l->last_error().exception_code, 2);
    std::array<std::uint16_t, 9> nine{};
    ASSERT_TRUE(l->read_input_registers(0, nine, kTimeoutMs));
    EXPECT_EQ(nine[0], 0x4C43);
    EXPECT_EQ(world_.light.get(LightChannel::kCoax).intensity_permille, 0) << "refused writes change nothing";
}

TEST_P(VirtualLightTest, WatchdogExpiryTurnsTheLightsOffOnTime) {
    start(options());
    auto l = link();
    ASSERT_TRUE(l);
    ASSERT_TRUE(l->write_register(0, 200, kTimeoutMs));  // watchdog 200 ms
    ASSERT_TRUE(l->write_register(2, 500, kTimeoutMs));  // coax 500 permille
    ASSERT_TRUE(l->write_coil(0, true, kTimeoutMs));     // coax on
    const MonotonicUs before_feed = monotonic_now_us();
    ASSERT_TRUE(l->write_register(1, 1, kTimeoutMs));  // the last feed
    const MonotonicUs after_feed = monotonic_now_us();
    ASSERT_TRUE(world_.light.get(LightChannel::kCoax).output_on);

    const MonotonicUs off = wait_until([&] { return !world_.light.get(LightChannel::kCoax).enabled; }, 2000);
    ASSERT_NE(off, 0U) << "the watchdog never switched coax off";
    EXPECT_GE(ms_between(before_feed, off), 200.0);
    EXPECT_LE(ms_between(after_feed, off), 230.0);
    EXPECT_FALSE(world_.light.get(LightChannel::kCoax).output_on);

    // What a master reads: enables cleared, device fault bit 1 set ...
    std::array<bool, 3> coils{true, true, true};
    ASSERT_TRUE(l->read_coils(0, coils, kTimeoutMs));
    EXPECT_FALSE(coils[0]);
    std::array<std::uint16_t, 1> faults{};
    ASSERT_TRUE(l->read_input_registers(2, faults, kTimeoutMs));
    EXPECT_EQ(faults[0], pm::device_fault::kWatchdogExpired);
    // ... until the next feed.
    ASSERT_TRUE(l->write_register(1, 2, kTimeoutMs));
    ASSERT_TRUE(l->read_input_registers(2, faults, kTimeoutMs));
    EXPECT_EQ(faults[0], 0);
    EXPECT_EQ(light_->counters().watchdog_expiries, 1U);
}

TEST_P(VirtualLightTest, OverTemperatureAfterDrivingHard) {
    VirtualLightOptions o = options();
    o.thermal.time_constant_s = 0.2;  // accelerated: trips after 0.2 * ln(60 / 5) = 0.50 s
    start(o);
    world_.gpio.set_level(SimLine::kLightEnable, true, monotonic_now_us());
    auto lc = controller(quick_controller());
    ASSERT_TRUE(lc);
    pm::ChannelSettings hard;
    hard.enabled = true;
    hard.intensity_permille = 1000;
    const MonotonicUs before_on = monotonic_now_us();
    ASSERT_TRUE(lc->set_channel(LightChannel::kCoax, hard));
    const MonotonicUs after_on = monotonic_now_us();

    MonotonicUs tripped = 0;
    double last_temp_c = 0.0;
    for (int i = 0; i < 300 && tripped == 0; ++i) {  // at most ~1.5 s
        auto st = lc->status();
        ASSERT_TRUE(st) << st.status().message();
        last_temp_c = st->temperature_c(LightChannel::kCoax);
        if (st->controller.channel(LightChannel::kCoax).faults.over_temperature) tripped = monotonic_now_us();
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ASSERT_NE(tripped, 0U) << "no over-temperature; last reading " << last_temp_c << " degC";
    // The 10 ms model step and the poll interval delay the observation.
    EXPECT_GE(ms_between(before_on, tripped), 470.0);
    EXPECT_LE(ms_between(after_on, tripped), 560.0);
    // Tripped, it cools (about 2.5 K per 10 ms at first) and is released at
    // 70 degC, so the reading that saw the trip lies between the two.
    EXPECT_GE(last_temp_c, 70.0);
    EXPECT_LE(last_temp_c, 81.0);
    const LightChannelTruth truth = world_.light.get(LightChannel::kCoax);
    EXPECT_TRUE(truth.enabled);
    EXPECT_FALSE(truth.output_on);
    EXPECT_EQ(truth.fault_bits, pm::channel_fault::kOverTemperature);
    EXPECT_FALSE(world_.light.get(LightChannel::kPhoto).fault_bits) << "photo was never on";
}

TEST_P(VirtualLightTest, FaultTimeoutMakesTheMasterTimeOut) {
    start(options());
    auto l = link();
    ASSERT_TRUE(l);
    std::array<std::uint16_t, 1> id{};
    ASSERT_TRUE(l->read_input_registers(0, id, kTimeoutMs));
    world_.faults.modbus_timeout = true;
    const MonotonicUs t0 = monotonic_now_us();
    auto st = l->read_input_registers(0, id, kTimeoutMs);
    const double took_ms = ms_between(t0, monotonic_now_us());
    ASSERT_FALSE(st);
    EXPECT_EQ(st.code(), StatusCode::kTimeout) << st.message();
    EXPECT_EQ(l->last_error().kind, ModbusErrorKind::kTimeout);
    EXPECT_GE(took_ms, 95.0);
    EXPECT_LE(took_ms, 300.0);
    EXPECT_GE(light_->counters().unanswered, 1U);

    world_.faults.modbus_timeout = false;
    ASSERT_TRUE(l->read_input_registers(0, id, kTimeoutMs)) << "answers again once the fault clears";
    EXPECT_EQ(id[0], 0x4C43);
}

TEST_P(VirtualLightTest, FaultExceptionAnswersEveryRequestWithIt) {
    start(options());
    auto l = link();
    ASSERT_TRUE(l);
    world_.faults.modbus_exception_code = 6;
    std::array<std::uint16_t, 1> id{};
    auto st = l->read_input_registers(0, id, kTimeoutMs);
    ASSERT_FALSE(st);
    EXPECT_EQ(l->last_error().kind, ModbusErrorKind::kException);
    EXPECT_EQ(l->last_error().exception_code, 6);
    EXPECT_TRUE(mentions(st.message(), "server device busy")) << st.message();
    EXPECT_FALSE(l->write_coil(0, true, kTimeoutMs));
    EXPECT_EQ(l->last_error().exception_code, 6);
    EXPECT_FALSE(world_.light.get(LightChannel::kCoax).enabled) << "a refused write is not executed";
    world_.faults.modbus_exception_code = 0;
    EXPECT_TRUE(l->read_input_registers(0, id, kTimeoutMs));
}

TEST_P(VirtualLightTest, FaultCrcErrorsCorruptRtuRepliesOnly) {
    start(options());
    auto l = link();
    ASSERT_TRUE(l);
    world_.faults.modbus_crc_errors_pct = 100.0;
    std::array<std::uint16_t, 1> id{};
    auto st = l->read_input_registers(0, id, kTimeoutMs);
    if (GetParam() == Transport::kRtu) {
        ASSERT_FALSE(st);
        EXPECT_EQ(st.code(), StatusCode::kProtocol) << st.message();
        EXPECT_EQ(l->last_error().kind, ModbusErrorKind::kBadCrc);
        EXPECT_EQ(light_->counters().crc_corrupted, 1U);
    } else {
        ASSERT_TRUE(st) << "TCP has no CRC: not applicable: " << st.message();
        EXPECT_EQ(light_->counters().crc_corrupted, 0U);
    }
    world_.faults.modbus_crc_errors_pct = 0.0;
    ASSERT_TRUE(l->read_input_registers(0, id, kTimeoutMs));
    EXPECT_EQ(id[0], 0x4C43);
}

TEST_P(VirtualLightTest, LightOvertempFaultShutsEveryChannelOff) {
    start(options());
    auto lc = controller(quick_controller());
    ASSERT_TRUE(lc);
    ASSERT_TRUE(lc->set_intensity(LightChannel::kLine, 700));
    ASSERT_TRUE(lc->set_enabled(LightChannel::kLine, true));
    ASSERT_TRUE(world_.light.get(LightChannel::kLine).output_on);
    world_.faults.light_overtemp = true;
    auto st = lc->status();
    ASSERT_TRUE(st) << st.status().message();
    for (const LightChannel c : pm::kAllLightChannels) {
        EXPECT_TRUE(st->controller.channel(c).faults.over_temperature) << pm::to_string(c);
    }
    ASSERT_NE(wait_until([&] { return !world_.light.get(LightChannel::kLine).output_on; }, 100), 0U);
    world_.faults.light_overtemp = false;
    ASSERT_NE(wait_until([&] { return world_.light.get(LightChannel::kLine).output_on; }, 100), 0U);
}

INSTANTIATE_TEST_SUITE_P(Transports, VirtualLightTest, ::testing::Values(Transport::kRtu, Transport::kTcp),
                         [](const ::testing::TestParamInfo<Transport>& p) {
                             return p.param == Transport::kRtu ? "Rtu" : "Tcp";
                         });

// ---- endpoints ----------------------------------------------------------------

TEST(VirtualLightEndpoints, PublishesTheTtyByLinkAndFileAndRemovesThem) {
    std::string tmpl = "/tmp/emask-light-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    const std::string dir = tmpl;
    World world(1);
    VirtualLightOptions o;
    o.rtu_link_path = dir + "/tty";
    o.rtu_path_file = dir + "/tty.path";
    o.print_rtu_path = false;
    {
        auto light = VirtualLight::start(world, o);
        ASSERT_TRUE(light) << light.status().message();
        const std::string tty = (*light)->rtu_tty_path();
        EXPECT_EQ(tty.rfind("/dev/pts/", 0), 0U) << tty;
        EXPECT_EQ(std::filesystem::read_symlink(o.rtu_link_path).string(), tty);
        std::ifstream file(o.rtu_path_file);
        std::string line;
        std::getline(file, line);
        EXPECT_EQ(line, tty);
        const auto eps = (*light)->endpoints();
        ASSERT_EQ(eps.size(), 3U);
        EXPECT_EQ(eps[0].first, "modbus-tcp");
        EXPECT_EQ(eps[0].second, "127.0.0.1:" + std::to_string((*light)->tcp_port()));
        EXPECT_NE((*light)->tcp_port(), 0);
        EXPECT_EQ(eps[1], (std::pair<std::string, std::string>{"modbus-rtu", tty}));
        EXPECT_EQ(eps[2], (std::pair<std::string, std::string>{"modbus-rtu-link", o.rtu_link_path}));
    }
    struct stat st {};
    EXPECT_NE(::lstat(o.rtu_link_path.c_str(), &st), 0) << "symlink left behind";
    EXPECT_NE(::lstat(o.rtu_path_file.c_str(), &st), 0) << "path file left behind";
    std::filesystem::remove_all(dir);
}

TEST(VirtualLightEndpoints, RefusesBadOptionsNamingThem) {
    World world(1);
    VirtualLightOptions o;
    o.rtu_enabled = false;
    o.slave_id = 0;
    auto a = VirtualLight::start(world, o);
    ASSERT_FALSE(a);
    EXPECT_EQ(a.status().code(), StatusCode::kInvalidArgument);
    EXPECT_TRUE(mentions(a.status().message(), "slave_id")) << a.status().message();
    o.slave_id = 1;
    o.tcp_host = "localhost";
    auto b = VirtualLight::start(world, o);
    ASSERT_FALSE(b);
    EXPECT_TRUE(mentions(b.status().message(), "tcp_host localhost")) << b.status().message();
    o.tcp_host = "127.0.0.1";
    o.thermal.clear_c = 90.0;
    auto c = VirtualLight::start(world, o);
    ASSERT_FALSE(c);
    EXPECT_TRUE(mentions(c.status().message(), "thermal.clear_c")) << c.status().message();
}

TEST(VirtualLightEndpoints, TwoTcpMastersAtOnce) {
    World world(1);
    VirtualLightOptions o;
    o.rtu_enabled = false;
    auto light = VirtualLight::start(world, o);
    ASSERT_TRUE(light) << light.status().message();
    const std::string url = "tcp:127.0.0.1:" + std::to_string((*light)->tcp_port()) + ":1";
    auto a = drivers::open_modbus_link(url, "a");
    auto b = drivers::open_modbus_link(url, "b");
    ASSERT_TRUE(a && b);
    ASSERT_TRUE((*a)->write_register(2, 123, kTimeoutMs));
    std::array<std::uint16_t, 1> v{};
    ASSERT_TRUE((*b)->read_holding_registers(2, v, kTimeoutMs));
    EXPECT_EQ(v[0], 123);
    ASSERT_TRUE((*a)->read_holding_registers(2, v, kTimeoutMs));
    EXPECT_EQ((*light)->counters().tcp_connections, 2U);
}

// ---- mbpoll: a Modbus master that is not ours ------------------------------------

constexpr const char* kMbpoll = "/usr/bin/mbpoll";

std::string run(const std::string& command) {
    std::string out;
    std::FILE* p = ::popen(command.c_str(), "r");
    if (p == nullptr) return out;
    std::array<char, 512> buf{};
    while (std::fgets(buf.data(), buf.size(), p) != nullptr) out += buf.data();
    ::pclose(p);
    return out;
}

TEST(VirtualLightMbpoll, ReadsTheDeviceIdOverTcp) {
    if (::access(kMbpoll, X_OK) != 0) GTEST_SKIP() << kMbpoll << " is not installed (apt install mbpoll)";
    World world(1);
    VirtualLightOptions o;
    o.rtu_enabled = false;
    auto light = VirtualLight::start(world, o);
    ASSERT_TRUE(light) << light.status().message();
    // Input registers (-t 3), references 1..3 = PDU addresses 0..2 (mbpoll
    // counts from 1), one poll, 1 s timeout; `timeout` bounds a hang.
    const std::string out =
        run("timeout 5 " + std::string(kMbpoll) + " -m tcp -a 1 -r 1 -t 3 -c 3 -1 -o 1 -p " +
            std::to_string((*light)->tcp_port()) + " 127.0.0.1 2>&1");
    EXPECT_TRUE(mentions(out, "[1]: \t19523")) << out;  // device id 0x4C43
    EXPECT_TRUE(mentions(out, "[2]: \t256")) << out;    // firmware 1.0
    EXPECT_TRUE(mentions(out, "[3]: \t0")) << out;      // no device faults
}

TEST(VirtualLightMbpoll, WritesAndReadsBackOverTheRtuPty) {
    if (::access(kMbpoll, X_OK) != 0) GTEST_SKIP() << kMbpoll << " is not installed (apt install mbpoll)";
    World world(1);
    VirtualLightOptions o;
    o.tcp_enabled = false;
    o.print_rtu_path = false;
    auto light = VirtualLight::start(world, o);
    ASSERT_TRUE(light) << light.status().message();
    const std::string serial = " -m rtu -a 1 -b 115200 -P none -o 1 " + (*light)->rtu_tty_path();
    // Holding register 3 (PDU 2) = coax intensity.
    const std::string wrote = run("timeout 5 " + std::string(kMbpoll) + serial + " -t 4 -r 3 777 2>&1");
    EXPECT_TRUE(mentions(wrote, "Written 1 references")) << wrote;
    EXPECT_EQ(world.light.get(LightChannel::kCoax).intensity_permille, 777);
    const std::string refused = run("timeout 5 " + std::string(kMbpoll) + serial + " -t 4 -r 3 1001 2>&1");
    EXPECT_TRUE(mentions(refused, "Illegal data value")) << refused;
    EXPECT_EQ(world.light.get(LightChannel::kCoax).intensity_permille, 777);
}

}  // namespace
}  // namespace emask::sim
