// emask-hw light: talk to the light controller over Modbus, through the same
// LightController the firmware uses.
//
//   emask-hw light --modbus tcp:127.0.0.1:1502:1 status
//   emask-hw light --modbus rtu:/dev/ttyUSB0:115200:8N1:1 set coax 400
//   emask-hw light --modbus URL on|off CHANNEL      (off also takes "all")
//   emask-hw light --modbus URL strobe CHANNEL WIDTH_US [--mode pulse|gated]
//   emask-hw light --modbus URL continuous CHANNEL
//
// The tool leaves the controller's watchdog alone unless --watchdog-ms is
// given (0 switches it off for bench work): it does not stay running to feed it.
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "emask/drivers/light_controller.hpp"
#include "emask/drivers/modbus_link.hpp"

namespace emask::hw {
namespace {

namespace pm = protocol::modbus;
using drivers::LightController;
using drivers::Status;
using drivers::StatusCode;

struct LightArgs {
    std::string url;
    std::uint32_t timeout_ms = 500;
    int watchdog_ms = -1;  // -1: leave alone
    bool skip_device_check = false;
    std::string channel;
    std::uint32_t permille = 0;
    std::uint32_t width_us = 0;
    std::string mode = "pulse";
};

[[noreturn]] void fail(const std::string& message) {
    std::cerr << "light: " << message << "\n";
    throw CLI::RuntimeError(1);
}

std::string hinted(const LightArgs& args, const Status& st) {
    if (st.code() == StatusCode::kTimeout) {
        return "no answer from " + args.url + " within " + std::to_string(args.timeout_ms) +
               " ms (is the controller powered? wiring: see docs/board-bringup.md)";
    }
    return st.message();
}

void check(const LightArgs& args, const Status& st) {
    if (!st) fail(hinted(args, st));
}

pm::LightChannel channel_of(const std::string& name) {
    auto c = pm::parse_light_channel(name);
    if (!c) fail("unknown channel \"" + name + "\" (expected coax, photo or line)");
    return *c;
}

std::unique_ptr<LightController> connect(const LightArgs& args) {
    drivers::ModbusLinkOptions link_options;
    link_options.connect_timeout_ms = args.timeout_ms;
    auto link = drivers::open_modbus_link(args.url, "--modbus", link_options);
    if (!link) fail(hinted(args, link.status()));

    drivers::LightControllerOptions options;
    options.timeout_ms = args.timeout_ms;
    options.attempts = 1;  // a person is watching: report the first failure
    options.check_device_id = !args.skip_device_check;
    options.manage_watchdog = args.watchdog_ms >= 0;
    if (options.manage_watchdog) options.watchdog_timeout_ms = static_cast<std::uint32_t>(args.watchdog_ms);
    auto lc = LightController::start(std::move(*link), options);
    if (!lc) fail(hinted(args, lc.status()));
    return std::move(*lc);
}

std::string channel_faults(const pm::ChannelFaults& f) {
    std::string s;
    auto add = [&](bool on, const char* name) {
        if (on) s += std::string(s.empty() ? "" : ",") + name;
    };
    add(f.over_temperature, "over-temperature");
    add(f.led_open, "led-open");
    add(f.led_short, "led-short");
    add(f.over_current, "over-current");
    if (f.unknown_bits != 0) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "unknown-0x%04X", static_cast<unsigned>(f.unknown_bits));
        add(true, buf);
    }
    return s.empty() ? "none" : s;
}

std::string device_faults(const pm::DeviceFaults& f) {
    std::string s;
    auto add = [&](bool on, const char* name) {
        if (on) s += std::string(s.empty() ? "" : ",") + name;
    };
    add(f.supply_under_voltage, "supply-under-voltage");
    add(f.watchdog_expired, "watchdog-expired");
    add(f.supply_over_voltage, "supply-over-voltage");
    add(f.config_invalid, "config-invalid");
    if (f.unknown_bits != 0) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "unknown-0x%04X", static_cast<unsigned>(f.unknown_bits));
        add(true, buf);
    }
    return s.empty() ? "none" : s;
}

void print_status(const LightArgs& args, LightController& lc) {
    auto st = lc.status();
    if (!st) fail(hinted(args, st.status()));
    const drivers::LightStatus& s = *st;
    char line[256];
    std::snprintf(line, sizeof line, "light controller %s: device 0x%04X, firmware %u.%u\n", args.url.c_str(),
                  static_cast<unsigned>(s.controller.device_id),
                  static_cast<unsigned>(s.controller.firmware.major),
                  static_cast<unsigned>(s.controller.firmware.minor));
    std::cout << line;
    if (s.settings.watchdog_timeout_ms == 0) {
        std::cout << "watchdog: off\n";
    } else {
        std::cout << "watchdog: " << s.settings.watchdog_timeout_ms << " ms (last feed "
                  << s.settings.watchdog_feed << ")\n";
    }
    std::cout << "device faults: " << device_faults(s.controller.device_faults) << "\n";
    for (pm::LightChannel c : pm::kAllLightChannels) {
        const pm::ChannelSettings& ch = s.channel(c);
        std::snprintf(line, sizeof line,
                      "%-5s %-3s intensity %4u permille, %s, strobe width %u us, max duty %u permille, "
                      "%.1f degC, faults: %s\n",
                      pm::to_string(c), ch.enabled ? "on" : "off",
                      static_cast<unsigned>(ch.intensity_permille), pm::to_string(ch.strobe_mode),
                      static_cast<unsigned>(ch.strobe_width_us), static_cast<unsigned>(ch.max_duty_permille),
                      s.temperature_c(c), channel_faults(s.controller.channel(c).faults).c_str());
        std::cout << line;
    }
    std::cout << "comms: " << s.comms.requests << " requests, " << s.comms.retries << " retries, "
              << s.comms.timeouts << " timeouts, " << s.comms.crc_errors << " CRC errors, "
              << s.comms.exceptions << " exceptions\n";
}

}  // namespace

void add_light_command(CLI::App& app) {
    auto args = std::make_shared<LightArgs>();
    CLI::App* light =
        app.add_subcommand("light", "Light controller over Modbus: status, set, on, off, strobe");
    light->require_subcommand(1);
    light
        ->add_option("--modbus", args->url,
                     "Link URL, e.g. rtu:/dev/ttyUSB0:115200:8N1:1 or tcp:127.0.0.1:1502:1")
        ->required();
    light->add_option("--timeout-ms", args->timeout_ms, "Per-request timeout")->check(CLI::Range(1, 60000));
    light->add_option("--watchdog-ms", args->watchdog_ms,
                      "Set the controller's watchdog timeout (0 = off); default: leave it");
    light->add_flag("--no-device-check", args->skip_device_check,
                    "Do not require the emask device id (0x4C43)");

    light->add_subcommand("status", "Settings read back, temperatures, faults, comms counters")
        ->callback([args] {
            auto lc = connect(*args);
            print_status(*args, *lc);
        });

    CLI::App* set = light->add_subcommand("set", "Set a channel's intensity and switch it on");
    set->add_option("channel", args->channel, "coax, photo or line")->required();
    set->add_option("permille", args->permille, "Intensity, 0..1000")->required();
    set->callback([args] {
        const pm::LightChannel c = channel_of(args->channel);
        auto lc = connect(*args);
        check(*args, lc->set_intensity(c, args->permille));
        check(*args, lc->set_enabled(c, true));
        std::cout << pm::to_string(c) << " on at " << args->permille << " permille\n";
    });

    CLI::App* on = light->add_subcommand("on", "Switch a channel on at its current intensity");
    on->add_option("channel", args->channel, "coax, photo or line")->required();
    on->callback([args] {
        const pm::LightChannel c = channel_of(args->channel);
        auto lc = connect(*args);
        check(*args, lc->set_enabled(c, true));
        std::cout << pm::to_string(c) << " on\n";
    });

    CLI::App* off = light->add_subcommand("off", "Switch a channel (or all) off");
    off->add_option("channel", args->channel, "coax, photo, line or all")->required();
    off->callback([args] {
        if (args->channel == "all") {
            auto lc = connect(*args);
            check(*args, lc->all_off());
            std::cout << "all channels off\n";
            return;
        }
        const pm::LightChannel c = channel_of(args->channel);
        auto lc = connect(*args);
        check(*args, lc->set_enabled(c, false));
        std::cout << pm::to_string(c) << " off\n";
    });

    CLI::App* strobe = light->add_subcommand("strobe", "Strobe a channel from the trigger input");
    strobe->add_option("channel", args->channel, "coax, photo or line")->required();
    strobe->add_option("width_us", args->width_us, "Pulse width, 1..1000000 us")->required();
    strobe->add_option("--mode", args->mode, "pulse (one pulse per trigger edge) or gated (on while high)")
        ->check(CLI::IsMember({"pulse", "gated"}));
    strobe->callback([args] {
        const pm::LightChannel c = channel_of(args->channel);
        const pm::StrobeMode mode =
            args->mode == "gated" ? pm::StrobeMode::kGated : pm::StrobeMode::kTriggeredPulse;
        auto lc = connect(*args);
        check(*args, lc->set_strobe(c, mode, args->width_us));
        std::cout << pm::to_string(c) << " strobe " << pm::to_string(mode) << " " << args->width_us
                  << " us\n";
    });

    CLI::App* continuous = light->add_subcommand("continuous", "Stop strobing: on while enabled");
    continuous->add_option("channel", args->channel, "coax, photo or line")->required();
    continuous->callback([args] {
        const pm::LightChannel c = channel_of(args->channel);
        auto lc = connect(*args);
        auto st = lc->status();
        if (!st) fail(hinted(*args, st.status()));
        check(*args, lc->set_strobe(c, pm::StrobeMode::kContinuous, st->channel(c).strobe_width_us));
        std::cout << pm::to_string(c) << " continuous\n";
    });
}

}  // namespace emask::hw
