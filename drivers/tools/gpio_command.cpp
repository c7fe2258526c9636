// emask-hw gpio get|set|watch: one raw line through the same backend the
// firmware uses, like gpioget / gpioset / gpiomon.
#include <poll.h>

#include <array>
#include <chrono>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "emask/drivers/gpio.hpp"

namespace emask::hw {
namespace {

using namespace emask::drivers;

[[noreturn]] void fail(const std::string& message) {
    std::cerr << message << "\n";
    throw CLI::RuntimeError(1);
}

struct GpioOptions {
    std::string device;
    std::string line;
    bool active_low = false;
    std::string bias = "as-is";
    int value = 0;
    double hold_s = 0.0;
    double timeout_s = 10.0;
};

struct OpenedLine {
    std::unique_ptr<GpioChip> chip;
    std::unique_ptr<GpioLine> line;
    std::string label;  // "GPIO17 (offset 17) on gpiochip0 [pinctrl-bcm2711]"
};

OpenedLine open_line(const GpioOptions& o, GpioDirection direction, bool events, bool initial) {
    auto url = parse_device_url(o.device, "--device");
    if (!url) fail("gpio: " + url.status().message());
    auto chip = open_gpio_chip(*url, "--device");
    if (!chip) fail(chip.status().message());
    auto ref = parse_gpio_line(o.line, "LINE");
    if (!ref) fail("gpio: " + ref.status().message());
    GpioLineRequest req;
    req.line = *ref;
    req.consumer = "emask-hw";
    req.direction = direction;
    req.edge_events = events;
    req.active_low = o.active_low;
    req.bias = gpio_bias_from_string(o.bias).value_or(GpioBias::kAsIs);
    req.initial_active = initial;
    auto line = (*chip)->request_line(req);
    if (!line) fail(line.status().message());
    OpenedLine out;
    out.label = ((*line)->name().empty() ? std::string("(unnamed)") : (*line)->name()) + " (offset " +
                std::to_string((*line)->offset()) + ") on " + (*chip)->label();
    out.line = std::move(*line);
    out.chip = std::move(*chip);
    return out;
}

void run_get(const GpioOptions& o) {
    OpenedLine l = open_line(o, GpioDirection::kInput, false, false);
    auto v = l.line->get();
    if (!v) fail(v.status().message());
    std::cout << l.label << " = " << (*v ? 1 : 0) << (o.active_low ? " (active-low)" : "") << "\n";
}

void run_set(const GpioOptions& o) {
    OpenedLine l = open_line(o, GpioDirection::kOutput, false, o.value != 0);
    std::cout << l.label << " <- " << o.value << (o.active_low ? " (active-low)" : "") << "\n";
    if (o.hold_s > 0.0) std::this_thread::sleep_for(std::chrono::duration<double>(o.hold_s));
    // On release the kernel keeps or resets the level as the chip driver
    // decides; --hold-s keeps it for a known time.
}

void run_watch(const GpioOptions& o) {
    OpenedLine l = open_line(o, GpioDirection::kInput, true, false);
    auto level = l.line->get();
    if (!level) fail(level.status().message());
    std::cout << "watching " << l.label << " for " << o.timeout_s << " s (now " << (*level ? 1 : 0) << ")\n";
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.timeout_s);
    std::optional<GpioEdge> last = *level ? GpioEdge::kRising : GpioEdge::kFalling;
    std::size_t count = 0;
    std::array<GpioLineEvent, 16> events{};
    for (;;) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0) break;
        pollfd p{l.line->event_fd(), POLLIN, 0};
        if (::poll(&p, 1, static_cast<int>(left.count()) + 1) <= 0) continue;
        auto n = l.line->read_events(events);
        if (!n) fail(n.status().message());
        for (std::size_t i = 0; i < *n; ++i) {
            const GpioLineEvent& e = events[i];
            std::cout << e.timestamp_us << " us  " << to_string(e.edge);
            if (last && *last == e.edge) std::cout << "  (an edge before this one was lost)";
            std::cout << "\n";
            last = e.edge;
        }
        if (*n == events.size())
            std::cout << "(16 events in one read: the kernel FIFO may have overflowed)\n";
        count += *n;
    }
    std::cout << count << " edge(s)\n";
}

}  // namespace

void add_gpio_command(CLI::App& app) {
    auto o = std::make_shared<GpioOptions>();
    CLI::App* cmd = app.add_subcommand("gpio", "Read, drive or watch one GPIO line");
    cmd->require_subcommand(1);
    cmd->add_option("--device", o->device, "GPIO chip URL, e.g. gpiod:gpiochip0 (or gpiod:<label>)")
        ->required();
    cmd->add_flag("--active-low", o->active_low, "Treat the line as active-low (values are logical)");
    cmd->add_option("--bias", o->bias, "as-is, disabled, pull-up or pull-down")
        ->check(CLI::IsMember({"as-is", "disabled", "pull-up", "pull-down"}));

    CLI::App* get = cmd->add_subcommand("get", "Request LINE as an input and print its level");
    get->add_option("LINE", o->line, "Line name (as gpioinfo shows it) or offset")->required();
    get->callback([o] { run_get(*o); });

    CLI::App* set = cmd->add_subcommand("set", "Request LINE as an output at VALUE");
    set->add_option("LINE", o->line, "Line name or offset")->required();
    set->add_option("VALUE", o->value, "0 or 1")->required()->check(CLI::IsMember({0, 1}));
    set->add_option("--hold-s", o->hold_s, "Keep the line requested this long before exiting")
        ->check(CLI::Range(0.0, 86400.0));
    set->callback([o] { run_set(*o); });

    CLI::App* watch = cmd->add_subcommand("watch", "Print LINE's edges with kernel timestamps");
    watch->add_option("LINE", o->line, "Line name or offset")->required();
    watch->add_option("--timeout-s", o->timeout_s, "How long to watch")->check(CLI::Range(0.001, 86400.0));
    watch->callback([o] { run_watch(*o); });
}

}  // namespace emask::hw
