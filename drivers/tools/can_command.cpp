// emask-hw can dump|send: look at the CAN bus through the same driver the
// firmware uses, in the syntax of can-utils' candump -L / cansend.
#include <csignal>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "emask/drivers/can_bus.hpp"
#include "emask/drivers/can_frame_text.hpp"
#include "emask/drivers/device_url.hpp"

namespace emask::hw {
namespace {

using namespace emask::drivers;

volatile std::sig_atomic_t g_interrupted = 0;

void on_signal(int) { g_interrupted = 1; }

[[noreturn]] void fail(const std::string& message) {
    std::cerr << "can: " << message << "\n";
    throw CLI::RuntimeError(1);
}

struct CanArgs {
    std::string bus;
    std::string frame;
    std::vector<std::string> ids;
    long long count = 0;       // 0 = until interrupted
    long long timeout_ms = 0;  // 0 = no limit
};

std::unique_ptr<CanBus> open_bus(const CanArgs& args) {
    auto bus = open_can_bus(args.bus, "--bus");
    if (!bus) fail(bus.status().message());
    return std::move(*bus);
}

std::string interface_of(const std::string& url) {
    auto parsed = parse_device_url(url, "--bus");
    return parsed ? parsed->field(0, url) : url;
}

void run_dump(const CanArgs& args) {
    std::vector<std::uint32_t> ids;
    for (const std::string& text : args.ids) {
        // The id alone, in cansend syntax: 3 hex digits or 8 for 29 bit.
        auto f = parse_can_frame_text(text + "#");
        if (!f) fail("--id " + text + ": expected 3 or 8 hex digits, e.g. 181");
        ids.push_back(f->can_id);
    }
    auto bus = open_bus(args);
    if (Status s = bus->set_filters(ids); !s) fail(s.message());
    const std::string iface = interface_of(args.bus);
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    const MonotonicUs end =
        args.timeout_ms > 0 ? bus->now_us() + static_cast<MonotonicUs>(args.timeout_ms) * 1000 : 0;
    long long seen = 0;
    while (!g_interrupted && (args.count == 0 || seen < args.count)) {
        if (end != 0 && bus->now_us() >= end) break;
        auto rx = bus->receive(100'000);
        if (!rx) {
            if (rx.status().code() == StatusCode::kTimeout) continue;
            fail(rx.status().message());
        }
        std::cout << format_can_log_line(*rx, iface) << "\n" << std::flush;
        ++seen;
    }
}

void run_send(const CanArgs& args) {
    auto frame = parse_can_frame_text(args.frame);
    if (!frame) fail(frame.status().message());
    auto bus = open_bus(args);
    if (Status s = bus->send(*frame); !s) fail(s.message());
}

}  // namespace

void add_can_command(CLI::App& app) {
    auto args = std::make_shared<CanArgs>();
    CLI::App* can = app.add_subcommand("can", "CAN bus: dump received frames, send one frame");
    can->require_subcommand(1);
    can->add_option("--bus", args->bus, "Bus URL, e.g. socketcan:can0")->required();

    CLI::App* dump = can->add_subcommand("dump", "Print frames and error reports as candump -L does");
    dump->add_option("--id", args->ids, "Only these ids (hex, repeatable), e.g. --id 181 --id 701");
    dump->add_option("--count", args->count, "Stop after this many frames (0 = until Ctrl-C)")
        ->check(CLI::NonNegativeNumber);
    dump->add_option("--timeout-ms", args->timeout_ms, "Stop after this long (0 = no limit)")
        ->check(CLI::NonNegativeNumber);
    dump->callback([args] { run_dump(*args); });

    CLI::App* send = can->add_subcommand("send", "Send one frame given as cansend does: ID#DATA");
    send->add_option("frame", args->frame, "e.g. 123#DEADBEEF, 1F334455#11.22, 123#R")->required();
    send->callback([args] { run_send(*args); });
}

}  // namespace emask::hw
