// emask-hw turntable: bring the turntable drive up by hand through the same
// CiA 402 master the firmware uses.
//
//   status   passive: SDO reads only (no NMT, no configuration, no motion)
//   enable   bring-up + operation enabled, held until Ctrl-C (or --hold-s)
//   spin V   profile velocity at V deg/s, held until Ctrl-C (or --hold-s)
//   goto D   profile position to D deg, then disable
//   home     homing (the configured method), then disable
//   stop     quick stop to standstill, then disable
//
// Leaving, the tool disables the drive and stops its heartbeat; the drive's
// own consumer (0x1016) then sees the master gone, as it should.
#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "emask/drivers/can_bus.hpp"
#include "emask/drivers/turntable.hpp"
#include "emask/protocol/canopen/cia402.hpp"
#include "emask/protocol/canopen/objects.hpp"
#include "emask/protocol/canopen/sdo_client.hpp"

namespace emask::hw {
namespace {

using namespace emask::drivers;
namespace co = emask::protocol::canopen;

volatile std::sig_atomic_t g_interrupted = 0;

void on_signal(int) { g_interrupted = 1; }

[[noreturn]] void fail(const std::string& message) {
    std::cerr << "turntable: " << message << "\n";
    throw CLI::RuntimeError(1);
}

void check(const Status& s) {
    if (!s) fail(s.message());
}

struct TurntableArgs {
    std::string bus;
    int node = 1;
    std::uint32_t counts_per_turn = 1U << 20;
    std::uint32_t sync_ms = 10;
    double timeout_s = 30;
    double hold_s = 0;  // 0 = until Ctrl-C
    double value = 0;   // spin deg/s, goto deg
};

std::unique_ptr<CanBus> open_bus(const TurntableArgs& args) {
    auto bus = open_can_bus(args.bus, "--bus");
    if (!bus) fail(bus.status().message());
    return std::move(*bus);
}

std::int64_t us(double seconds) { return static_cast<std::int64_t>(seconds * 1e6); }

void print_status(const TurntableStatus& s) {
    char line[320];
    std::snprintf(
        line, sizeof line,
        "phase %s, activity %s, state %s, mode %d, position %.3f deg (wrapped %.3f), velocity %.3f deg/s, "
        "homed %s, fault %s",
        to_string(s.phase), to_string(s.activity),
        s.power_state ? co::cia402::to_string(*s.power_state) : "unknown", s.mode_display, s.position_deg,
        s.position_wrapped_deg, s.velocity_deg_per_s, s.homed ? "yes" : "no", to_string(s.fault));
    std::cout << line << "\n";
    if (s.faulted()) std::cout << "  " << s.fault_text() << "\n";
}

// ---- status: SDO reads, no side effects on the drive

Expected<std::uint32_t> sdo_read(CanBus& bus, std::uint8_t node, std::uint16_t index, std::uint8_t sub,
                                 std::int64_t timeout_us) {
    co::SdoClient client(node);
    std::array<std::uint8_t, 8> buffer{};
    auto first = client.start_upload(index, sub, buffer);
    if (!first) return Status(StatusCode::kInvalidArgument, first.error().message());
    if (Status s = bus.send(*first); !s) return s;
    const MonotonicUs deadline = bus.now_us() + static_cast<MonotonicUs>(timeout_us);
    char what[64];
    std::snprintf(what, sizeof what, "SDO read 0x%04X:%u from node %u", index, sub, node);
    while (true) {
        const MonotonicUs now = bus.now_us();
        if (now >= deadline) {
            if (auto step = client.on_timeout(); step.frame) (void)bus.send(*step.frame);
            return Status(StatusCode::kTimeout,
                          std::string(what) +
                              ": no answer (is the drive powered, are --node and the bitrate "
                              "right?)");
        }
        auto rx = bus.receive(static_cast<std::int64_t>(deadline - now));
        if (!rx) {
            if (rx.status().code() == StatusCode::kTimeout) continue;
            return rx.status();
        }
        if (rx->is_error()) continue;
        const co::SdoStep step = client.on_frame(rx->frame);
        if (step.status == co::SdoStatus::kSend && step.frame) {
            if (Status s = bus.send(*step.frame); !s) return s;
        } else if (step.status == co::SdoStatus::kDone) {
            std::uint32_t v = 0;
            for (std::size_t i = 0; i < step.size && i < 4; ++i)
                v |= static_cast<std::uint32_t>(buffer[i]) << (8 * i);
            return v;
        } else if (step.status == co::SdoStatus::kAborted) {
            char buf[160];
            std::snprintf(buf, sizeof buf, "%s: abort 0x%08X (%s)", what, co::to_u32(step.abort_code),
                          co::to_string(step.abort_code));
            return Status(StatusCode::kProtocol, buf);
        }
    }
}

void run_status(const TurntableArgs& args) {
    auto bus = open_bus(args);
    const auto node = static_cast<std::uint8_t>(args.node);
    const std::uint32_t id = 0x580U + node;
    check(bus->set_filters(std::span<const std::uint32_t>(&id, 1)));
    const std::int64_t timeout = 500'000;
    auto read = [&](std::uint16_t index) {
        auto v = sdo_read(*bus, node, index, 0, timeout);
        if (!v) fail(v.status().message());
        return *v;
    };
    const std::uint32_t device_type = read(co::od::kDeviceType);
    const auto statusword = static_cast<std::uint16_t>(read(co::od::kStatusword));
    const auto mode = static_cast<std::int8_t>(read(co::od::kModesOfOperationDisplay));
    const auto position = static_cast<std::int32_t>(read(co::od::kPositionActualValue));
    const auto velocity = static_cast<std::int32_t>(read(co::od::kVelocityActualValue));
    const auto error_code = static_cast<std::uint16_t>(read(co::od::kErrorCode));
    const auto state = co::cia402::decode_power_state(statusword);
    const double per_count = 360.0 / static_cast<double>(args.counts_per_turn);
    char line[320];
    std::snprintf(
        line, sizeof line,
        "node %d: device type 0x%08X, statusword 0x%04X (%s), mode %d, position %d counts = %.3f deg, "
        "velocity %.3f deg/s, error code 0x%04X",
        args.node, device_type, statusword, state ? co::cia402::to_string(*state) : "no state", mode,
        position, position * per_count, velocity * per_count, error_code);
    std::cout << line << "\n";
}

// ---- active commands through the master

std::unique_ptr<Turntable> bring_up(CanBus& bus, const TurntableArgs& args) {
    TurntableConfig config;
    config.node_id = static_cast<std::uint8_t>(args.node);
    if (config.master_node_id == config.node_id) config.master_node_id = 126;
    config.counts_per_turn = args.counts_per_turn;
    config.sync_period_us = args.sync_ms * 1000;
    auto table = Turntable::create(bus, config, "--node/--counts-per-turn/--sync-ms");
    if (!table) fail(table.status().message());
    check((*table)->start());
    return std::move(*table);
}

void enable(Turntable& t, const TurntableArgs& args) {
    check(t.enable());
    check(t.run_until(
        [](const TurntableStatus& s) { return s.enabled && s.activity == TurntableActivity::kIdle; },
        us(args.timeout_s), "operation enabled"));
}

void leave(Turntable& t) {
    if (t.status().faulted()) return;
    if (t.disable())
        (void)t.run_until([](const TurntableStatus& s) { return s.activity == TurntableActivity::kIdle; },
                          3'000'000, "shutdown");
}

void hold(Turntable& t, const TurntableArgs& args) {
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    const MonotonicUs end =
        args.hold_s > 0 ? t.bus().now_us() + static_cast<MonotonicUs>(us(args.hold_s)) : 0;
    MonotonicUs next_print = 0;
    while (!g_interrupted && (end == 0 || t.bus().now_us() < end)) {
        (void)t.poll(100'000);
        if (t.status().faulted()) {
            print_status(t.status());
            fail(t.status().fault_text());
        }
        if (t.bus().now_us() >= next_print) {
            print_status(t.status());
            next_print = t.bus().now_us() + 1'000'000;
        }
    }
}

void run_active(const TurntableArgs& args, const std::string& action) {
    auto bus = open_bus(args);
    auto table = bring_up(*bus, args);
    Turntable& t = *table;
    if (action == "stop") {
        check(t.quick_stop());
        check(t.run_until([](const TurntableStatus& s) { return s.activity == TurntableActivity::kIdle; },
                          us(args.timeout_s), "quick stop"));
        print_status(t.status());
        leave(t);
        return;
    }
    enable(t, args);
    if (action == "enable") {
        print_status(t.status());
        hold(t, args);
    } else if (action == "spin") {
        check(t.spin(args.value));
        check(t.run_until([](const TurntableStatus& s) { return s.activity == TurntableActivity::kSpinning; },
                          us(args.timeout_s), "profile velocity mode"));
        hold(t, args);
        check(t.stop());
        (void)t.run_until([](const TurntableStatus& s) { return s.activity == TurntableActivity::kIdle; },
                          us(args.timeout_s), "standstill");
    } else if (action == "goto") {
        check(t.move_to(args.value));
        check(t.run_until([](const TurntableStatus& s) { return s.activity == TurntableActivity::kIdle; },
                          us(args.timeout_s), "the target position"));
    } else if (action == "home") {
        check(t.home());
        check(t.run_until([](const TurntableStatus& s) { return s.homed; }, us(args.timeout_s), "homing"));
    }
    print_status(t.status());
    leave(t);
}

}  // namespace

void add_turntable_command(CLI::App& app) {
    auto args = std::make_shared<TurntableArgs>();
    CLI::App* tt =
        app.add_subcommand("turntable", "Turntable drive (CiA 402 over CAN): enable, home, spin, goto, ...");
    tt->require_subcommand(1);
    tt->add_option("--bus", args->bus, "Bus URL, e.g. socketcan:can0")->required();
    tt->add_option("--node", args->node, "Drive node id")->check(CLI::Range(1, 127))->required();
    tt->add_option("--counts-per-turn", args->counts_per_turn, "Drive position counts per table turn")
        ->check(CLI::Range(360U, 0x7FFFFFFFU));
    tt->add_option("--sync-ms", args->sync_ms, "SYNC period")->check(CLI::Range(1U, 1000U));
    tt->add_option("--timeout-s", args->timeout_s, "How long each step may take")->check(CLI::PositiveNumber);
    tt->add_option("--hold-s", args->hold_s, "enable/spin: hold this long (0 = until Ctrl-C)")
        ->check(CLI::NonNegativeNumber);

    tt->add_subcommand("status", "Read state, mode, position, velocity by SDO (changes nothing)")
        ->callback([args] { run_status(*args); });
    tt->add_subcommand("enable", "Bring up and enable; hold until Ctrl-C")->callback([args] {
        run_active(*args, "enable");
    });
    tt->add_subcommand("home", "Run homing, then disable")->callback([args] { run_active(*args, "home"); });
    CLI::App* spin = tt->add_subcommand("spin", "Spin at DEG_PER_S until Ctrl-C, then stop and disable");
    spin->add_option("deg_per_s", args->value, "Velocity, deg/s (signed)")->required();
    spin->callback([args] { run_active(*args, "spin"); });
    CLI::App* go = tt->add_subcommand("goto", "Move to DEG (absolute), then disable");
    go->add_option("deg", args->value, "Target angle, deg")->required();
    go->callback([args] { run_active(*args, "goto"); });
    tt->add_subcommand("stop", "Quick stop to standstill, then disable")->callback([args] {
        run_active(*args, "stop");
    });
}

}  // namespace emask::hw
