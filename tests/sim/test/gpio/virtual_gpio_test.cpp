// The firmware's real GPIO role layer (open_gpio on simgpio:PATH) and raw
// simgpio clients against a running VirtualGpio (docs/sim/gpio.md).
#include "emask/sim/virtual_gpio.hpp"

#include <gtest/gtest.h>
#include <poll.h>
#include <stdlib.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "emask/drivers/gpio.hpp"
#include "emask/drivers/sim_socket.hpp"
#include "emask/protocol/sim/gpio_wire.hpp"

namespace emask::sim {
namespace {

namespace ps = emask::protocol::sim;
using drivers::GpioConfig;
using drivers::GpioEdge;
using drivers::GpioLineConfig;
using drivers::GpioLineRef;
using drivers::GpioRole;
using drivers::monotonic_now_us;
using drivers::StatusCode;
using namespace std::chrono_literals;

GpioLineConfig by_name(const char* name) {
    GpioLineConfig c;
    c.line.name = name;
    return c;
}

GpioConfig board_config(const char* consumer = "emaskd") {
    GpioConfig cfg;
    cfg.consumer = consumer;
    cfg.set(GpioRole::kLightEnable, by_name("LIGHT_ENABLE"));
    cfg.set(GpioRole::kStrobe, by_name("STROBE"));
    cfg.set(GpioRole::kEstop, by_name("ESTOP"));
    cfg.set(GpioRole::kStartButton, by_name("START_BUTTON"));
    return cfg;
}

// Polls `cond` every millisecond for at most `limit`; true if it held.
template <typename F>
bool eventually(F cond, std::chrono::milliseconds limit = 1000ms) {
    const auto end = std::chrono::steady_clock::now() + limit;
    while (std::chrono::steady_clock::now() < end) {
        if (cond()) return true;
        std::this_thread::sleep_for(1ms);
    }
    return cond();
}

class VirtualGpioTest : public ::testing::Test {
protected:
    void SetUp() override {
        std::string tmpl = (std::filesystem::temp_directory_path() / "emask-gpio-XXXXXX").string();
        ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
        dir_ = tmpl;
        options_.socket_path = dir_ + "/gpio.sock";
        start();
    }
    void TearDown() override {
        sim_.reset();
        std::error_code ec;
        std::filesystem::remove_all(dir_, ec);
    }
    void start() {
        auto sim = VirtualGpio::start(world_, options_);
        ASSERT_TRUE(sim) << sim.status().message();
        sim_ = std::move(*sim);
    }
    std::string url_text() const { return "simgpio:" + options_.socket_path; }
    drivers::DeviceUrl url() const { return *drivers::parse_device_url(url_text(), "gpio.chip"); }

    std::unique_ptr<drivers::Gpio> open(const GpioConfig& cfg) {
        auto gpio = drivers::open_gpio(url(), cfg, "gpio");
        EXPECT_TRUE(gpio) << gpio.status().message();
        return gpio ? std::move(*gpio) : nullptr;
    }

    // A raw simgpio client: the handshake, then records by hand.
    drivers::UniqueFd raw_client() {
        auto fd = drivers::connect_sim_socket(options_.socket_path, ps::SimService::kGpio, ps::SimRole::kPeer,
                                              "raw test client");
        EXPECT_TRUE(fd) << fd.status().message();
        return fd ? std::move(*fd) : drivers::UniqueFd();
    }
    template <std::size_t N>
    void send(int fd, const std::array<std::uint8_t, N>& bytes) {
        ASSERT_TRUE(drivers::send_sim_record(fd, std::span<const std::uint8_t>(bytes.data(), N), 500));
    }
    ps::GpioMessage receive(int fd) {
        std::array<std::uint8_t, ps::kGpioMaxRecordBytes> buf{};
        auto n = drivers::receive_sim_record(fd, buf, 1000);
        EXPECT_TRUE(n) << n.status().message();
        if (!n) return ps::GpioChipInfoRequest{};
        auto m = ps::decode_gpio_message(std::span<const std::uint8_t>(buf.data(), *n));
        EXPECT_TRUE(m) << m.error().message();
        return m ? *m : ps::GpioMessage(ps::GpioChipInfoRequest{});
    }
    ps::GpioLineReply request(int fd, ps::GpioLineRequest m) {
        send(fd, ps::encode_gpio(m));
        auto reply = receive(fd);
        EXPECT_TRUE(std::holds_alternative<ps::GpioLineReply>(reply));
        return std::holds_alternative<ps::GpioLineReply>(reply) ? std::get<ps::GpioLineReply>(reply)
                                                                : ps::GpioLineReply{};
    }

    World world_{1};
    VirtualGpioOptions options_;
    std::unique_ptr<VirtualGpio> sim_;
    std::string dir_;
};

TEST_F(VirtualGpioTest, TheChipLooksLikeAGpioChip) {
    auto chip = drivers::open_gpio_chip(url(), "gpio.chip");
    ASSERT_TRUE(chip) << chip.status().message();
    EXPECT_EQ((*chip)->label(), "simgpio0 [emask-sim]");
    EXPECT_EQ((*chip)->line_count(), kSimLineCount + 2);
    EXPECT_EQ((*chip)->url(), url_text());
    const char* names[] = {"ESTOP",        "START_BUTTON",     "STROBE",
                           "LIGHT_ENABLE", "PROJECTOR_ENABLE", "STATUS_LED"};
    for (std::uint32_t i = 0; i < 6; ++i) {
        auto off = (*chip)->find_line(GpioLineRef{names[i], std::nullopt});
        ASSERT_TRUE(off) << off.status().message();
        EXPECT_EQ(*off, i);
    }
    EXPECT_TRUE((*chip)->find_line(GpioLineRef{"", 7}));
    auto beyond = (*chip)->find_line(GpioLineRef{"", 8});
    ASSERT_FALSE(beyond);
    EXPECT_EQ(beyond.status().code(), StatusCode::kNotFound);
    EXPECT_NE(beyond.status().message().find("no line 8 (8 lines"), std::string::npos)
        << beyond.status().message();
    EXPECT_EQ(sim_->endpoints(),
              (std::vector<std::pair<std::string, std::string>>{{"gpio", options_.socket_path}}));
}

TEST_F(VirtualGpioTest, OutputsReachTheWorldStampedWhenSet) {
    GpioConfig cfg = board_config();
    GpioLineConfig projector = by_name("PROJECTOR_ENABLE");
    projector.initial_active = true;
    cfg.set(GpioRole::kProjectorEnable, projector);
    const auto t0 = monotonic_now_us();
    auto gpio = open(cfg);
    ASSERT_TRUE(gpio);
    const auto t1 = monotonic_now_us();
    EXPECT_TRUE(world_.gpio.level(SimLine::kProjectorEnable));  // initial value applied at request
    EXPECT_EQ(world_.gpio.rising_edges(SimLine::kProjectorEnable, t0, t1 + 1).size(), 1U);
    EXPECT_FALSE(world_.gpio.level(SimLine::kLightEnable));

    const auto before = monotonic_now_us();
    ASSERT_TRUE(gpio->set(GpioRole::kLightEnable, true));
    const auto after = monotonic_now_us();
    EXPECT_TRUE(world_.gpio.level(SimLine::kLightEnable));  // set() returns once applied
    const auto edges = world_.gpio.rising_edges(SimLine::kLightEnable, 0, after + 1);
    ASSERT_EQ(edges.size(), 1U);
    EXPECT_GE(edges[0], before);
    EXPECT_LE(edges[0], after);
    auto back = gpio->get(GpioRole::kLightEnable);
    ASSERT_TRUE(back);
    EXPECT_TRUE(*back);

    // Strobe pulses: every one reaches the world, in order.
    const auto s0 = monotonic_now_us();
    for (int i = 0; i < 10; ++i) {
        ASSERT_TRUE(gpio->set(GpioRole::kStrobe, true));
        ASSERT_TRUE(gpio->set(GpioRole::kStrobe, false));
    }
    const auto s1 = monotonic_now_us();
    EXPECT_EQ(world_.gpio.rising_edges(SimLine::kStrobe, s0, s1 + 1).size(), 10U);
    EXPECT_FALSE(world_.gpio.level(SimLine::kStrobe));
    // One set() is a round trip over a Unix socket: far below a millisecond
    // on an idle machine; 20 ms bounds a loaded CI box.
    EXPECT_LT((s1 - s0) / 20, 20'000U);
}

TEST_F(VirtualGpioTest, InputEdgesReachWaitEventWithTheWorldsTimestamps) {
    auto gpio = open(board_config());
    ASSERT_TRUE(gpio);
    auto none = gpio->wait_event(20ms);
    ASSERT_FALSE(none);
    EXPECT_EQ(none.status().code(), StatusCode::kTimeout);

    const auto t = monotonic_now_us();
    world_.gpio.set_level(SimLine::kEstop, true, t);
    auto ev = gpio->wait_event(1000ms);
    const auto got_at = monotonic_now_us();
    ASSERT_TRUE(ev) << ev.status().message();
    EXPECT_EQ(ev->role, GpioRole::kEstop);
    EXPECT_EQ(ev->edge, GpioEdge::kRising);
    EXPECT_EQ(ev->timestamp_us, t);  // stamped when the level changed, not when read
    EXPECT_FALSE(ev->after_loss);
    EXPECT_LT(got_at - t, 100'000U);  // delivered promptly
    auto level = gpio->get(GpioRole::kEstop);
    ASSERT_TRUE(level);
    EXPECT_TRUE(*level);

    world_.gpio.set_level(SimLine::kStartButton, true, t + 10);
    world_.gpio.set_level(SimLine::kEstop, false, t + 20);
    auto a = gpio->wait_event(1000ms);
    auto b = gpio->wait_event(1000ms);
    ASSERT_TRUE(a && b);
    // Two lines, two descriptors: each event names its role and edge.
    const bool estop_first = a->role == GpioRole::kEstop;
    const auto& estop = estop_first ? *a : *b;
    const auto& button = estop_first ? *b : *a;
    EXPECT_EQ(estop.role, GpioRole::kEstop);
    EXPECT_EQ(estop.edge, GpioEdge::kFalling);
    EXPECT_EQ(estop.timestamp_us, t + 20);
    EXPECT_EQ(button.role, GpioRole::kStartButton);
    EXPECT_EQ(button.edge, GpioEdge::kRising);
    EXPECT_EQ(button.timestamp_us, t + 10);
    EXPECT_EQ(gpio->stats().events, 3U);
    EXPECT_EQ(gpio->stats().suspected_lost, 0U);
    // The server counts after its send returns, so the client may be faster.
    EXPECT_TRUE(eventually([&] { return sim_->stats().events_sent == 3U; }));
    EXPECT_EQ(sim_->stats().events_dropped, 0U);
}

TEST_F(VirtualGpioTest, EachEventLineHasItsOwnDescriptorReadableOnlyWithEvents) {
    auto chip = drivers::open_gpio_chip(url(), "gpio.chip");
    ASSERT_TRUE(chip);
    drivers::GpioLineRequest r;
    r.edge_events = true;
    r.line.offset = 0;
    auto estop = (*chip)->request_line(r);
    r.line.offset = 1;
    auto button = (*chip)->request_line(r);
    ASSERT_TRUE(estop && button) << (estop ? button.status().message() : estop.status().message());
    ASSERT_GE((*estop)->event_fd(), 0);
    ASSERT_NE((*estop)->event_fd(), (*button)->event_fd());
    pollfd p[2] = {{(*estop)->event_fd(), POLLIN, 0}, {(*button)->event_fd(), POLLIN, 0}};
    EXPECT_EQ(::poll(p, 2, 0), 0);

    world_.gpio.set_level(SimLine::kStartButton, true, monotonic_now_us());
    ASSERT_EQ(::poll(p, 2, 1000), 1);
    EXPECT_EQ(p[0].revents, 0);
    EXPECT_EQ(p[1].revents, POLLIN);
    std::array<drivers::GpioLineEvent, 4> events{};
    auto none = (*estop)->read_events(events);
    ASSERT_TRUE(none);
    EXPECT_EQ(*none, 0U);
    auto one = (*button)->read_events(events);
    ASSERT_TRUE(one);
    EXPECT_EQ(*one, 1U);
    EXPECT_EQ(events[0].edge, GpioEdge::kRising);
    EXPECT_EQ(::poll(p, 2, 0), 0);  // drained

    // An output has no event descriptor, and set() on an input is refused.
    drivers::GpioLineRequest out;
    out.line.name = "STATUS_LED";
    out.direction = drivers::GpioDirection::kOutput;
    auto led = (*chip)->request_line(out);
    ASSERT_TRUE(led) << led.status().message();
    EXPECT_EQ((*led)->event_fd(), -1);
    EXPECT_EQ((*led)->name(), "STATUS_LED");
    EXPECT_EQ((*led)->offset(), 5U);
    EXPECT_EQ((*estop)->set(true).code(), StatusCode::kBadState);
    EXPECT_EQ((*led)->read_events(events).status().code(), StatusCode::kBadState);
}

TEST_F(VirtualGpioTest, DebounceHoldsBackABounceAndDeliversTheSettledLevel) {
    GpioConfig cfg = board_config();
    GpioLineConfig button = by_name("START_BUTTON");
    button.debounce_us = 20'000;
    cfg.set(GpioRole::kStartButton, button);
    auto gpio = open(cfg);
    ASSERT_TRUE(gpio);

    // A press that bounces, and ends released (a bounce on release).
    const auto t0 = monotonic_now_us();
    world_.gpio.set_level(SimLine::kStartButton, true, t0);
    world_.gpio.set_level(SimLine::kStartButton, false, t0 + 1000);
    world_.gpio.set_level(SimLine::kStartButton, true, t0 + 2000);
    world_.gpio.set_level(SimLine::kStartButton, false, t0 + 3000);

    auto first = gpio->wait_event(1000ms);
    ASSERT_TRUE(first) << first.status().message();
    EXPECT_EQ(first->edge, GpioEdge::kRising);
    EXPECT_EQ(first->timestamp_us, t0);  // no added latency for the first edge

    auto settled = gpio->wait_event(1000ms);
    const auto settled_at = monotonic_now_us();
    ASSERT_TRUE(settled) << settled.status().message();
    EXPECT_EQ(settled->edge, GpioEdge::kFalling);
    EXPECT_EQ(settled->timestamp_us, t0 + 3000);  // the last held-back edge's time
    EXPECT_GE(settled_at, t0 + 20'000);           // not before the window closed
    EXPECT_LT(settled_at, t0 + 200'000);          // and promptly after
    EXPECT_EQ(gpio->stats().debounced, 3U);
    EXPECT_EQ(gpio->wait_event(40ms).status().code(), StatusCode::kTimeout);  // nothing more
}

TEST_F(VirtualGpioTest, ActiveLowInvertsValuesAndEdges) {
    GpioConfig cfg = board_config();
    GpioLineConfig estop = by_name("ESTOP");
    estop.active_low = true;
    cfg.set(GpioRole::kEstop, estop);
    GpioLineConfig light = by_name("LIGHT_ENABLE");
    light.active_low = true;
    cfg.set(GpioRole::kLightEnable, light);
    auto gpio = open(cfg);
    ASSERT_TRUE(gpio);

    // Inactive at request: an active-low output starts high.
    EXPECT_TRUE(world_.gpio.level(SimLine::kLightEnable));
    ASSERT_TRUE(gpio->set(GpioRole::kLightEnable, true));
    EXPECT_FALSE(world_.gpio.level(SimLine::kLightEnable));
    auto light_active = gpio->get(GpioRole::kLightEnable);
    ASSERT_TRUE(light_active);
    EXPECT_TRUE(*light_active);

    auto pressed = gpio->get(GpioRole::kEstop);  // the world's ESTOP is low
    ASSERT_TRUE(pressed);
    EXPECT_TRUE(*pressed);
    const auto t = monotonic_now_us();
    world_.gpio.set_level(SimLine::kEstop, true, t);
    auto ev = gpio->wait_event(1000ms);
    ASSERT_TRUE(ev) << ev.status().message();
    EXPECT_EQ(ev->edge, GpioEdge::kFalling);  // high = inactive
    EXPECT_EQ(ev->timestamp_us, t);
    auto released = gpio->get(GpioRole::kEstop);
    ASSERT_TRUE(released);
    EXPECT_FALSE(*released);
}

TEST_F(VirtualGpioTest, ASecondClientIsToldWhoHoldsTheLine) {
    auto first = open(board_config("emaskd"));
    ASSERT_TRUE(first);
    auto second = drivers::open_gpio(url(), board_config("intruder"), "gpio");
    ASSERT_FALSE(second);
    EXPECT_EQ(second.status().code(), StatusCode::kBusy);
    const std::string& msg = second.status().message();
    EXPECT_NE(msg.find("gpio.light_enable"), std::string::npos) << msg;
    EXPECT_NE(msg.find("in use by 'emaskd'"), std::string::npos) << msg;
    EXPECT_NE(msg.find(url_text()), std::string::npos) << msg;

    // A failed create released what it had; once the first client is gone
    // the line is free at once.
    first.reset();
    auto third = drivers::open_gpio(url(), board_config("intruder"), "gpio");
    EXPECT_TRUE(third) << third.status().message();
}

TEST_F(VirtualGpioTest, AnUnknownLineNameIsNamedWithASuggestion) {
    GpioConfig cfg = board_config();
    cfg.set(GpioRole::kEstop, by_name("ESTPO"));
    auto gpio = drivers::open_gpio(url(), cfg, "gpio");
    ASSERT_FALSE(gpio);
    EXPECT_EQ(gpio.status().code(), StatusCode::kNotFound);
    const std::string& msg = gpio.status().message();
    EXPECT_NE(msg.find("gpio.estop"), std::string::npos) << msg;
    EXPECT_NE(msg.find("no line named 'ESTPO'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("did you mean 'ESTOP'"), std::string::npos) << msg;

    cfg.set(GpioRole::kEstop, by_name("GPIO17"));  // nothing close: the list of names instead
    auto far = drivers::open_gpio(url(), cfg, "gpio");
    ASSERT_FALSE(far);
    EXPECT_EQ(far.status().message().find("did you mean"), std::string::npos) << far.status().message();
    EXPECT_NE(far.status().message().find("ESTOP, START_BUTTON, STROBE"), std::string::npos)
        << far.status().message();
}

TEST_F(VirtualGpioTest, TheSimulatorGoingAwayIsDisconnected) {
    auto gpio = open(board_config());
    ASSERT_TRUE(gpio);
    ASSERT_TRUE(gpio->set(GpioRole::kLightEnable, true));
    sim_.reset();
    EXPECT_FALSE(world_.gpio.level(SimLine::kLightEnable));  // the chip powered off

    const auto t0 = std::chrono::steady_clock::now();
    auto ev = gpio->wait_event(2000ms);
    const auto waited = std::chrono::steady_clock::now() - t0;
    ASSERT_FALSE(ev);
    EXPECT_EQ(ev.status().code(), StatusCode::kDisconnected) << ev.status().message();
    EXPECT_LT(waited, 500ms);  // woken by the hang-up, not by the timeout
    EXPECT_NE(ev.status().message().find("gpio.estop"), std::string::npos) << ev.status().message();
    auto set = gpio->set(GpioRole::kLightEnable, false);
    EXPECT_EQ(set.code(), StatusCode::kDisconnected) << set.message();
    EXPECT_EQ(gpio->get(GpioRole::kEstop).status().code(), StatusCode::kDisconnected);
    gpio.reset();  // releasing against a dead simulator does not hang

    auto again = drivers::open_gpio(url(), board_config(), "gpio");
    ASSERT_FALSE(again);
    EXPECT_EQ(again.status().code(), StatusCode::kNotFound);
    EXPECT_NE(again.status().message().find("is emask-sim running?"), std::string::npos)
        << again.status().message();
}

TEST_F(VirtualGpioTest, AMalformedClientIsDroppedAndTheOthersAreStillServed) {
    auto gpio = open(board_config());
    ASSERT_TRUE(gpio);

    const std::vector<std::vector<std::uint8_t>> bad{
        {0x42, 1, 2},                                               // unknown type
        {0x05, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0},                       // GetValue one byte short
        {0x90, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0,         // an EdgeEvent: only the
         0,    0, 0, 0, 0, 0, 0, 0},                                // simulator sends those
        std::vector<std::uint8_t>(ps::kGpioMaxRecordBytes + 1, 1),  // longer than any record
    };
    for (std::size_t i = 0; i < bad.size(); ++i) {
        auto raw = raw_client();
        ASSERT_TRUE(raw);
        ASSERT_TRUE(drivers::send_sim_record(raw.get(), bad[i], 500));
        std::array<std::uint8_t, 64> buf{};
        auto n = drivers::receive_sim_record(raw.get(), buf, 1000);
        ASSERT_FALSE(n) << "case " << i;
        EXPECT_EQ(n.status().code(), StatusCode::kDisconnected)
            << "case " << i << ": " << n.status().message();
    }
    EXPECT_EQ(sim_->stats().malformed, bad.size());

    // The well-behaved client never noticed.
    ASSERT_TRUE(gpio->set(GpioRole::kLightEnable, true));
    EXPECT_TRUE(world_.gpio.level(SimLine::kLightEnable));
    const auto t = monotonic_now_us();
    world_.gpio.set_level(SimLine::kEstop, true, t);
    auto ev = gpio->wait_event(1000ms);
    ASSERT_TRUE(ev) << ev.status().message();
    EXPECT_EQ(ev->timestamp_us, t);
}

TEST_F(VirtualGpioTest, ReleasedOutputsFallLow) {
    auto gpio = open(board_config());
    ASSERT_TRUE(gpio);
    ASSERT_TRUE(gpio->set(GpioRole::kLightEnable, true));
    ASSERT_TRUE(gpio->set(GpioRole::kStrobe, true));
    gpio.reset();  // release is confirmed before the destructor returns
    EXPECT_FALSE(world_.gpio.level(SimLine::kLightEnable));
    EXPECT_FALSE(world_.gpio.level(SimLine::kStrobe));

    // A client that dies without releasing: its lines fall low too.
    auto raw = raw_client();
    ASSERT_TRUE(raw);
    ps::GpioLineRequest m;
    m.request_id = 7;
    m.name = "LIGHT_ENABLE";
    m.output = true;
    m.initial_high = true;
    m.consumer = "crasher";
    const auto reply = request(raw.get(), m);
    EXPECT_EQ(reply.status, ps::GpioStatus::kOk) << reply.text;
    EXPECT_EQ(reply.offset, 3U);
    EXPECT_TRUE(reply.level_high);
    EXPECT_TRUE(world_.gpio.level(SimLine::kLightEnable));
    raw.reset();
    EXPECT_TRUE(eventually([&] { return !world_.gpio.level(SimLine::kLightEnable); }));
    auto again = open(board_config());
    EXPECT_TRUE(again);
}

TEST_F(VirtualGpioTest, TheRawProtocolRefusesWhatAChipRefuses) {
    auto holder = raw_client();
    auto other = raw_client();
    ASSERT_TRUE(holder && other);

    ps::GpioLineRequest estop;
    estop.request_id = 1;
    estop.name = "ESTOP";
    estop.edge_events = true;
    estop.consumer = "holder";
    const auto granted = request(holder.get(), estop);
    ASSERT_EQ(granted.status, ps::GpioStatus::kOk) << granted.text;
    EXPECT_NE(granted.handle, 0U);
    EXPECT_FALSE(granted.level_high);

    auto busy = request(other.get(), estop);
    EXPECT_EQ(busy.status, ps::GpioStatus::kBusy);
    EXPECT_EQ(busy.text, "holder");
    EXPECT_EQ(busy.handle, 0U);

    ps::GpioLineRequest drive_switch;
    drive_switch.request_id = 2;
    drive_switch.offset = 1;  // START_BUTTON
    drive_switch.output = true;
    auto refused = request(other.get(), drive_switch);
    EXPECT_EQ(refused.status, ps::GpioStatus::kInvalid);
    EXPECT_EQ(refused.text, "START_BUTTON is wired to a switch: it can only be an input");

    ps::GpioLineRequest events_on_output;
    events_on_output.request_id = 3;
    events_on_output.offset = 2;
    events_on_output.output = true;
    events_on_output.edge_events = true;
    EXPECT_EQ(request(other.get(), events_on_output).status, ps::GpioStatus::kInvalid);

    ps::GpioLineRequest nowhere;
    nowhere.request_id = 4;
    nowhere.offset = 8;
    auto missing = request(other.get(), nowhere);
    EXPECT_EQ(missing.status, ps::GpioStatus::kNotFound);
    EXPECT_EQ(missing.text, "no line 8 (8 lines)");

    // A set on an input, and with a handle nobody holds.
    send(other.get(), ps::encode_gpio(ps::GpioSetValue{5, 0, granted.handle, true}));
    auto on_input = receive(other.get());
    ASSERT_TRUE(std::holds_alternative<ps::GpioValueReply>(on_input));
    EXPECT_EQ(std::get<ps::GpioValueReply>(on_input).status, ps::GpioStatus::kInvalid);
    send(other.get(), ps::encode_gpio(ps::GpioGetValue{6, 0, granted.handle + 100}));
    auto unknown = receive(other.get());
    ASSERT_TRUE(std::holds_alternative<ps::GpioValueReply>(unknown));
    EXPECT_EQ(std::get<ps::GpioValueReply>(unknown).status, ps::GpioStatus::kInvalid);

    // Line info shows the holder, as gpioinfo would.
    send(other.get(), ps::encode_gpio(ps::GpioLineInfoRequest{8, 0}));
    auto info = receive(other.get());
    ASSERT_TRUE(std::holds_alternative<ps::GpioLineInfoReply>(info));
    const auto& li = std::get<ps::GpioLineInfoReply>(info);
    EXPECT_TRUE(li.used);
    EXPECT_TRUE(li.edge_events);
    EXPECT_EQ(li.name, "ESTOP");
    EXPECT_EQ(li.consumer, "holder");

    // Events are numbered per request.
    const auto t = monotonic_now_us();
    world_.gpio.set_level(SimLine::kEstop, true, t);
    world_.gpio.set_level(SimLine::kEstop, false, t + 5);
    auto e1 = receive(holder.get());
    auto e2 = receive(holder.get());
    ASSERT_TRUE(std::holds_alternative<ps::GpioEdgeEvent>(e1) &&
                std::holds_alternative<ps::GpioEdgeEvent>(e2));
    EXPECT_EQ(std::get<ps::GpioEdgeEvent>(e1).sequence, 1U);
    EXPECT_EQ(std::get<ps::GpioEdgeEvent>(e1).edge, ps::GpioWireEdge::kRising);
    EXPECT_EQ(std::get<ps::GpioEdgeEvent>(e2).sequence, 2U);
    EXPECT_EQ(std::get<ps::GpioEdgeEvent>(e2).edge, ps::GpioWireEdge::kFalling);
    EXPECT_EQ(std::get<ps::GpioEdgeEvent>(e2).timestamp_us, t + 5);

    // An explicit release frees the line for the other client.
    send(holder.get(), ps::encode_gpio(ps::GpioRelease{9, 0, granted.handle}));
    auto rel = receive(holder.get());
    ASSERT_TRUE(std::holds_alternative<ps::GpioValueReply>(rel));
    EXPECT_EQ(std::get<ps::GpioValueReply>(rel).type, ps::GpioMessageType::kReleaseReply);
    EXPECT_EQ(std::get<ps::GpioValueReply>(rel).status, ps::GpioStatus::kOk);
    EXPECT_EQ(request(other.get(), estop).status, ps::GpioStatus::kOk);
}

TEST_F(VirtualGpioTest, WrongSocketsAndOptionsAreNamed) {
    VirtualGpioOptions bad = options_;
    bad.socket_path = dir_ + "/other.sock";
    bad.spare_lines = 59;
    auto too_many = VirtualGpio::start(world_, bad);
    ASSERT_FALSE(too_many);
    EXPECT_EQ(too_many.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(too_many.status().message().find("spare_lines = 59"), std::string::npos);

    auto twice = VirtualGpio::start(world_, options_);
    ASSERT_FALSE(twice);
    EXPECT_EQ(twice.status().code(), StatusCode::kBusy);
    EXPECT_NE(twice.status().message().find(options_.socket_path), std::string::npos);

    auto bad_url = drivers::parse_device_url("simgpio:" + options_.socket_path + ":extra", "gpio.chip");
    ASSERT_TRUE(bad_url);
    auto chip = drivers::open_gpio_chip(*bad_url, "gpio.chip");
    ASSERT_FALSE(chip);
    EXPECT_EQ(chip.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(chip.status().message().find("expected simgpio:PATH"), std::string::npos);
}

}  // namespace
}  // namespace emask::sim
