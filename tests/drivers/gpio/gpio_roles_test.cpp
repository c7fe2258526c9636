// The Gpio role layer over an in-process fake chip: requests, resolution,
// set/get, one pollable fd, timestamps, debounce settling, loss flags.
// Also the real libgpiod backend's error paths (no gpiochip here).
#include <gtest/gtest.h>

#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <deque>
#include <map>
#include <memory>

#include "emask/drivers/gpio.hpp"

namespace emask::drivers {
namespace {

using namespace std::chrono_literals;

// State shared by the fake chip, its lines and the test.
struct FakeBoard {
    struct Line {
        bool requested = false;
        GpioLineRequest request;
        bool level = false;  // logical
        std::deque<GpioLineEvent> events;
        int fd = -1;  // eventfd (semaphore): one count per pending event
    };
    std::map<std::uint32_t, Line> lines;
    std::string fail_request_on;  // a line name whose request fails (busy)

    ~FakeBoard() {
        for (auto& [offset, l] : lines) {
            if (l.fd >= 0) ::close(l.fd);
        }
    }
    void edge(std::uint32_t offset, GpioEdge e, MonotonicUs ts) {
        Line& l = lines.at(offset);
        l.level = e == GpioEdge::kRising;
        l.events.push_back({e, ts});
        const std::uint64_t one = 1;
        (void)!::write(l.fd, &one, sizeof one);
    }
};

class FakeLine final : public GpioLine {
public:
    FakeLine(std::shared_ptr<FakeBoard> board, std::uint32_t offset)
        : board_(std::move(board)), offset_(offset) {
        name_ = "GPIO" + std::to_string(offset);
    }
    ~FakeLine() override { board_->lines.at(offset_).requested = false; }
    std::uint32_t offset() const noexcept override { return offset_; }
    const std::string& name() const noexcept override { return name_; }
    GpioDirection direction() const noexcept override { return line().request.direction; }
    Status set(bool active) override {
        if (direction() != GpioDirection::kOutput) return Status(StatusCode::kBadState, "input");
        board_->lines.at(offset_).level = active;
        return Status::ok();
    }
    Expected<bool> get() override { return line().level; }
    int event_fd() const noexcept override { return line().request.edge_events ? line().fd : -1; }
    Expected<std::size_t> read_events(std::span<GpioLineEvent> out) override {
        FakeBoard::Line& l = board_->lines.at(offset_);
        std::size_t n = 0;
        while (n < out.size() && !l.events.empty()) {
            out[n++] = l.events.front();
            l.events.pop_front();
            std::uint64_t one = 0;
            (void)!::read(l.fd, &one, sizeof one);
        }
        return n;
    }

private:
    const FakeBoard::Line& line() const { return board_->lines.at(offset_); }
    std::shared_ptr<FakeBoard> board_;
    std::uint32_t offset_;
    std::string name_;
};

class FakeChip final : public GpioChip {
public:
    explicit FakeChip(std::shared_ptr<FakeBoard> board) : board_(std::move(board)) {}
    const std::string& url() const noexcept override { return url_; }
    const std::string& label() const noexcept override { return url_; }
    std::uint32_t line_count() const noexcept override { return 32; }
    Expected<std::uint32_t> find_line(const GpioLineRef& ref) override {
        if (ref.offset) {
            if (*ref.offset < 32) return *ref.offset;
        } else if (ref.name.rfind("GPIO", 0) == 0) {
            return static_cast<std::uint32_t>(std::stoul(ref.name.substr(4)));
        }
        return Status(StatusCode::kNotFound, "fake: no line " + ref.text());
    }
    Expected<std::unique_ptr<GpioLine>> request_line(const GpioLineRequest& r) override {
        auto offset = find_line(r.line);
        if (!offset) return offset.status();
        if (board_->fail_request_on == "GPIO" + std::to_string(*offset))
            return Status(StatusCode::kBusy, "fake: in use by 'other'");
        FakeBoard::Line& l = board_->lines[*offset];
        if (l.requested) return Status(StatusCode::kBusy, "fake: requested twice");
        l.requested = true;
        l.request = r;
        if (r.direction == GpioDirection::kOutput) l.level = r.initial_active;
        if (l.fd < 0) l.fd = ::eventfd(0, EFD_NONBLOCK | EFD_SEMAPHORE | EFD_CLOEXEC);
        std::unique_ptr<GpioLine> line = std::make_unique<FakeLine>(board_, *offset);
        return line;
    }

private:
    std::shared_ptr<FakeBoard> board_;
    std::string url_ = "fake:chip";
};

GpioLineConfig at(std::string_view text) {
    GpioLineConfig c;
    c.line = *parse_gpio_line(text, "test");
    return c;
}

GpioConfig board_config() {
    GpioConfig c;
    c.consumer = "emaskd";
    c.set(GpioRole::kEstop, at("GPIO4"));
    GpioLineConfig light = at("17");
    light.active_low = true;
    light.initial_active = false;
    c.set(GpioRole::kLightEnable, light);
    GpioLineConfig led = at("GPIO22");
    led.initial_active = true;
    c.set(GpioRole::kStatusLed, led);
    GpioLineConfig button = at("GPIO5");
    button.bias = GpioBias::kPullUp;
    button.active_low = true;
    button.debounce_us = 5000;
    c.set(GpioRole::kStartButton, button);
    return c;
}

std::unique_ptr<Gpio> make(const std::shared_ptr<FakeBoard>& board, const GpioConfig& cfg = board_config()) {
    auto gpio = Gpio::create(std::make_unique<FakeChip>(board), cfg, "gpio");
    EXPECT_TRUE(gpio) << gpio.status().message();
    return gpio ? std::move(*gpio) : nullptr;
}

TEST(GpioRolesTest, RequestsEachRoleWithItsSettings) {
    auto board = std::make_shared<FakeBoard>();
    auto gpio = make(board);
    ASSERT_TRUE(gpio);
    const auto& estop = board->lines.at(4).request;
    EXPECT_EQ(estop.direction, GpioDirection::kInput);
    EXPECT_TRUE(estop.edge_events);
    EXPECT_EQ(estop.consumer, "emaskd");
    const auto& light = board->lines.at(17).request;
    EXPECT_EQ(light.direction, GpioDirection::kOutput);
    EXPECT_TRUE(light.active_low);
    EXPECT_FALSE(light.edge_events);
    EXPECT_TRUE(board->lines.at(22).level);  // status_led initial_active
    EXPECT_EQ(board->lines.at(5).request.bias, GpioBias::kPullUp);
    EXPECT_TRUE(gpio->has(GpioRole::kStartButton));
    EXPECT_FALSE(gpio->has(GpioRole::kStrobe));
    gpio.reset();
    EXPECT_FALSE(board->lines.at(4).requested);  // released with the Gpio
}

TEST(GpioRolesTest, SetAndGetByRole) {
    auto board = std::make_shared<FakeBoard>();
    auto gpio = make(board);
    ASSERT_TRUE(gpio->set(GpioRole::kLightEnable, true));
    EXPECT_TRUE(board->lines.at(17).level);
    EXPECT_EQ(gpio->get(GpioRole::kLightEnable).value(), true);
    const Status input = gpio->set(GpioRole::kEstop, true);
    EXPECT_EQ(input.code(), StatusCode::kInvalidArgument);
    EXPECT_NE(input.message().find("gpio.estop: is an input role"), std::string::npos);
    const Status absent = gpio->set(GpioRole::kStrobe, true);
    EXPECT_NE(absent.message().find("gpio.strobe: not configured"), std::string::npos);
    board->lines.at(4).level = true;
    EXPECT_EQ(gpio->get(GpioRole::kEstop).value(), true);
    EXPECT_FALSE(gpio->get(GpioRole::kProjectorEnable));
}

TEST(GpioRolesTest, EventsArriveThroughOneFdWithKernelTimestamps) {
    auto board = std::make_shared<FakeBoard>();
    auto gpio = make(board);
    pollfd p{gpio->event_fd(), POLLIN, 0};
    EXPECT_EQ(::poll(&p, 1, 0), 0);
    auto none = gpio->wait_event(20ms);
    ASSERT_FALSE(none);
    EXPECT_EQ(none.status().code(), StatusCode::kTimeout);
    board->edge(4, GpioEdge::kRising, 1'000'000);
    EXPECT_EQ(::poll(&p, 1, 0), 1);  // the firmware's loop wakes on one fd
    auto e = gpio->wait_event(100ms);
    ASSERT_TRUE(e) << e.status().message();
    EXPECT_EQ(e->role, GpioRole::kEstop);
    EXPECT_EQ(e->edge, GpioEdge::kRising);
    EXPECT_EQ(e->timestamp_us, 1'000'000U);
    EXPECT_FALSE(e->after_loss);
    board->edge(4, GpioEdge::kFalling, 1'000'100);
    board->edge(5, GpioEdge::kRising, 1'000'200);
    std::array<GpioEvent, 8> out{};
    auto n = gpio->poll_events(out);
    ASSERT_TRUE(n);
    ASSERT_EQ(*n, 2U);
    EXPECT_EQ(out[0].role, GpioRole::kEstop);
    EXPECT_EQ(out[1].role, GpioRole::kStartButton);
    EXPECT_EQ(gpio->stats().events, 3U);
}

TEST(GpioRolesTest, LostEdgesAreFlaggedAndCounted) {
    auto board = std::make_shared<FakeBoard>();
    auto gpio = make(board);
    board->edge(4, GpioEdge::kRising, 10);
    board->edge(4, GpioEdge::kRising, 20);  // a falling edge never reached us
    auto a = gpio->wait_event(10ms);
    auto b = gpio->wait_event(10ms);
    ASSERT_TRUE(a);
    ASSERT_TRUE(b);
    EXPECT_FALSE(a->after_loss);
    EXPECT_TRUE(b->after_loss);
    EXPECT_EQ(gpio->stats().suspected_lost, 1U);
}

TEST(GpioRolesTest, FullKernelBatchesAreReported) {
    auto board = std::make_shared<FakeBoard>();
    auto gpio = make(board);
    for (int i = 0; i < 20; ++i)
        board->edge(4, i % 2 == 0 ? GpioEdge::kRising : GpioEdge::kFalling,
                    static_cast<MonotonicUs>(100 + i));
    std::array<GpioEvent, 32> out{};
    auto n = gpio->poll_events(out);
    ASSERT_TRUE(n);
    EXPECT_EQ(*n, 20U);
    EXPECT_EQ(gpio->stats().full_reads, 1U);
    EXPECT_EQ(gpio->stats().suspected_lost, 0U);
}

TEST(GpioRolesTest, DebouncedButtonSettlesThroughWaitEvent) {
    auto board = std::make_shared<FakeBoard>();
    auto gpio = make(board);
    const MonotonicUs t0 = monotonic_now_us();
    board->edge(5, GpioEdge::kRising, t0);         // press: delivered at once
    board->edge(5, GpioEdge::kFalling, t0 + 100);  // bounce
    board->edge(5, GpioEdge::kRising, t0 + 200);   // bounce
    board->edge(5, GpioEdge::kFalling, t0 + 300);  // a quick tap: released
    auto press = gpio->wait_event(100ms);
    ASSERT_TRUE(press);
    EXPECT_EQ(press->edge, GpioEdge::kRising);
    ASSERT_TRUE(gpio->next_deadline_us());
    EXPECT_EQ(*gpio->next_deadline_us(), t0 + 5000);
    auto release = gpio->wait_event(1000ms);  // wakes at the settle deadline, not the timeout
    ASSERT_TRUE(release) << release.status().message();
    EXPECT_EQ(release->role, GpioRole::kStartButton);
    EXPECT_EQ(release->edge, GpioEdge::kFalling);
    EXPECT_EQ(release->timestamp_us, t0 + 300);
    EXPECT_LT(monotonic_now_us(), t0 + 500'000);
    EXPECT_EQ(gpio->stats().debounced, 3U);
    EXPECT_FALSE(gpio->next_deadline_us());
}

TEST(GpioRolesTest, DuplicateAfterResolvingNameAndOffset) {
    auto board = std::make_shared<FakeBoard>();
    GpioConfig cfg = board_config();
    cfg.set(GpioRole::kStrobe, at("GPIO17"));  // the light_enable line, by name
    auto gpio = Gpio::create(std::make_unique<FakeChip>(board), cfg, "gpio");
    ASSERT_FALSE(gpio);
    EXPECT_EQ(gpio.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(gpio.status().message().find(
                  "gpio.strobe: line GPIO17 is offset 17, already used by gpio.light_enable"),
              std::string::npos)
        << gpio.status().message();
    for (const auto& [offset, l] : board->lines) EXPECT_FALSE(l.requested) << offset;  // nothing requested
}

TEST(GpioRolesTest, BackendErrorsArePrefixedWithTheRole) {
    auto board = std::make_shared<FakeBoard>();
    board->fail_request_on = "GPIO22";
    auto gpio = Gpio::create(std::make_unique<FakeChip>(board), board_config(), "board.gpio");
    ASSERT_FALSE(gpio);
    EXPECT_EQ(gpio.status().code(), StatusCode::kBusy);
    EXPECT_EQ(gpio.status().message(), "board.gpio.status_led: fake: in use by 'other'");
    for (const auto& [offset, l] : board->lines) EXPECT_FALSE(l.requested) << offset;  // all released again
    GpioConfig missing = board_config();
    missing.set(GpioRole::kProjectorEnable, at("GPIO99"));
    auto g2 = Gpio::create(std::make_unique<FakeChip>(board), missing, "gpio");
    ASSERT_FALSE(g2);
    EXPECT_EQ(g2.status().code(), StatusCode::kNotFound);
    EXPECT_NE(g2.status().message().find("gpio.projector_enable"), std::string::npos);
}

TEST(GpiodBackend, AbsentChipNamesChipKeyAndGpioinfo) {
    auto url = parse_device_url("gpiod:gpiochip99", "board.gpio.chip");
    ASSERT_TRUE(url);
    auto chip = open_gpio_chip(*url, "board.gpio.chip");
    ASSERT_FALSE(chip);
    EXPECT_EQ(chip.status().code(), StatusCode::kNotFound);
    const std::string& m = chip.status().message();
    EXPECT_NE(m.find("gpiochip99"), std::string::npos) << m;
    EXPECT_NE(m.find("board.gpio.chip"), std::string::npos) << m;
    EXPECT_NE(m.find("gpioinfo"), std::string::npos) << m;
}

TEST(GpiodBackend, NonChipFileIsRefused) {
    auto url = parse_device_url("gpiod:/dev/null", "gpio.chip");
    ASSERT_TRUE(url);
    auto chip = open_gpio_chip(*url, "gpio.chip");
    ASSERT_FALSE(chip);
    EXPECT_NE(chip.status().code(), StatusCode::kOk);
    EXPECT_NE(chip.status().message().find("/dev/null"), std::string::npos) << chip.status().message();
}

TEST(GpiodBackend, OpenGpioChecksTheConfigFirstAndDispatchesBySchemes) {
    auto url = parse_device_url("gpiod:gpiochip99", "gpio.chip");
    ASSERT_TRUE(url);
    GpioConfig bad;  // no mandatory roles: reported before the chip is looked for
    auto g = open_gpio(*url, bad, "gpio");
    ASSERT_FALSE(g);
    EXPECT_EQ(g.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(g.status().message().find("gpio.light_enable: missing"), std::string::npos)
        << g.status().message();
    auto absent = open_gpio(*url, board_config(), "gpio");
    EXPECT_EQ(absent.status().code(), StatusCode::kNotFound);
    auto sim = parse_device_url("pigpio:0", "gpio.chip");
    ASSERT_TRUE(sim);
    auto unknown = open_gpio_chip(*sim, "gpio.chip");
    ASSERT_FALSE(unknown);
    EXPECT_EQ(unknown.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(unknown.status().message().find("unknown GPIO scheme 'pigpio' (known: gpiod"),
              std::string::npos)
        << unknown.status().message();
}

}  // namespace
}  // namespace emask::drivers
