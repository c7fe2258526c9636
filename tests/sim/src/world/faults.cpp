#include <charconv>
#include <cmath>
#include <string>

#include "emask/sim/world.hpp"

namespace emask::sim {
namespace {

using drivers::Status;
using drivers::StatusCode;

constexpr FaultInfo kCatalogue[] = {
    {"can.drop", "PCT", "lose each CAN frame with probability PCT % (0..100), for every receiver at once"},
    {"can.delay", "MS", "deliver every CAN frame MS ms late (0..10000), keeping bus order"},
    {"drive.heartbeat_stop", "[on|off]",
     "the drive stops producing heartbeats (it keeps answering SDO and PDO)"},
    {"drive.fault", "CODE",
     "the drive faults with EMCY error CODE (hex 0x1000..0xffff): fault reaction, then Fault"},
    {"drive.stall", "on|off",
     "the motor stops turning while commanded (following error, then an EMCY fault)"},
    {"modbus.timeout", "on|off", "the light controller stops answering Modbus requests"},
    {"modbus.crc_errors", "PCT", "corrupt the CRC of PCT % (0..100) of the RTU replies"},
    {"modbus.exception", "CODE", "answer every Modbus request with exception CODE (1..11; 0 = off)"},
    {"light.overtemp", "on|off", "every light channel reads over-temperature and shuts off"},
    {"camera.drop", "PCT", "the sensor skips PCT % (0..100) of the frames (sequence numbers jump)"},
    {"camera.timestamp_jitter", "US", "add a uniform +-US us error (0..100000) to reported frame timestamps"},
    {"camera.stall", "MS", "no frames for the next MS ms (0..60000)"},
    {"gpio.estop", "on|off", "press (on) or release (off) the e-stop"},
    {"gpio.button", "press", "press and release the start button (100 ms)"},
    {"hid.unplug", "", "pull the virtual USB cable: both HID ends see the disconnect"},
    {"hid.replug", "", "plug the virtual USB cable back in"},
};

Status bad(std::string_view name, const std::string& why) {
    return Status(StatusCode::kInvalidArgument, "fault " + std::string(name) + ": " + why);
}

Status want_args(std::string_view name, std::span<const std::string> args, std::size_t n,
                 std::string_view usage) {
    if (args.size() == n) return Status::ok();
    return bad(name, "takes " + (n == 0 ? std::string("no argument") : "argument " + std::string(usage)) +
                         ", got " + std::to_string(args.size()));
}

drivers::Expected<double> number(std::string_view name, const std::string& text, double lo, double hi) {
    double v = 0;
    const char* end = text.data() + text.size();
    auto [p, ec] = std::from_chars(text.data(), end, v);
    if (ec != std::errc() || p != end || !std::isfinite(v))
        return bad(name, "'" + text + "' is not a number");
    if (v < lo || v > hi)
        return bad(name, text + " is out of range " + std::to_string(static_cast<long long>(lo)) + ".." +
                             std::to_string(static_cast<long long>(hi)));
    return v;
}

drivers::Expected<std::uint32_t> integer(std::string_view name, const std::string& text, std::uint32_t lo,
                                         std::uint32_t hi) {
    std::uint32_t v = 0;
    int base = 10;
    std::string_view digits = text;
    if (digits.size() > 2 && digits[0] == '0' && (digits[1] == 'x' || digits[1] == 'X')) {
        base = 16;
        digits.remove_prefix(2);
    }
    const char* end = digits.data() + digits.size();
    auto [p, ec] = std::from_chars(digits.data(), end, v, base);
    if (digits.empty() || ec != std::errc() || p != end) return bad(name, "'" + text + "' is not an integer");
    if (v < lo || v > hi)
        return bad(name, text + " is out of range " + std::to_string(lo) + ".." + std::to_string(hi));
    return v;
}

drivers::Expected<bool> on_off(std::string_view name, const std::string& text) {
    if (text == "on") return true;
    if (text == "off") return false;
    return bad(name, "expected on or off, got '" + text + "'");
}

}  // namespace

std::span<const FaultInfo> fault_catalogue() noexcept { return kCatalogue; }

Status apply_fault(World& world, std::string_view name, std::span<const std::string> args) {
    Faults& f = world.faults;
    const auto one = [&](std::string_view usage) { return want_args(name, args, 1, usage); };
    const auto none = [&] { return want_args(name, args, 0, ""); };
    const auto now = drivers::monotonic_now_us();

    if (name == "can.drop" || name == "modbus.crc_errors" || name == "camera.drop") {
        if (Status s = one("PCT"); !s) return s;
        auto v = number(name, args[0], 0, 100);
        if (!v) return v.status();
        (name == "can.drop"      ? f.can_drop_pct
         : name == "camera.drop" ? f.camera_drop_pct
                                 : f.modbus_crc_errors_pct)
            .store(*v);
        return Status::ok();
    }
    if (name == "can.delay") {
        if (Status s = one("MS"); !s) return s;
        auto v = integer(name, args[0], 0, 10000);
        if (!v) return v.status();
        f.can_delay_ms.store(*v);
        return Status::ok();
    }
    if (name == "drive.heartbeat_stop") {
        // Bare, as before, stops the heartbeat; `off` restores it, so a test
        // can check that the latched fault clears once its cause is gone.
        if (args.empty()) {
            f.drive_heartbeat_stop.store(true);
            return Status::ok();
        }
        if (Status s = one("[on|off]"); !s) return s;
        auto v = on_off(name, args[0]);
        if (!v) return v.status();
        f.drive_heartbeat_stop.store(*v);
        return Status::ok();
    }
    if (name == "drive.fault") {
        if (Status s = one("CODE"); !s) return s;
        auto v = integer(name, args[0], 0x1000, 0xffff);
        if (!v) return v.status();
        f.drive_fault_code.store(*v);
        f.drive_fault_serial.fetch_add(1);
        return Status::ok();
    }
    if (name == "drive.stall" || name == "modbus.timeout" || name == "light.overtemp") {
        if (Status s = one("on|off"); !s) return s;
        auto v = on_off(name, args[0]);
        if (!v) return v.status();
        (name == "drive.stall"      ? f.drive_stall
         : name == "modbus.timeout" ? f.modbus_timeout
                                    : f.light_overtemp)
            .store(*v);
        return Status::ok();
    }
    if (name == "modbus.exception") {
        if (Status s = one("CODE"); !s) return s;
        auto v = integer(name, args[0], 0, 11);
        if (!v) return v.status();
        f.modbus_exception_code.store(*v);
        return Status::ok();
    }
    if (name == "camera.timestamp_jitter") {
        if (Status s = one("US"); !s) return s;
        auto v = integer(name, args[0], 0, 100000);
        if (!v) return v.status();
        f.camera_timestamp_jitter_us.store(*v);
        return Status::ok();
    }
    if (name == "camera.stall") {
        if (Status s = one("MS"); !s) return s;
        auto v = integer(name, args[0], 0, 60000);
        if (!v) return v.status();
        f.camera_stall_until_us.store(now + static_cast<drivers::MonotonicUs>(*v) * 1000U);
        return Status::ok();
    }
    if (name == "gpio.estop") {
        if (Status s = one("on|off"); !s) return s;
        auto v = on_off(name, args[0]);
        if (!v) return v.status();
        world.gpio.set_level(SimLine::kEstop, *v, now);
        return Status::ok();
    }
    if (name == "gpio.button") {
        if (Status s = one("press"); !s) return s;
        if (args[0] != "press") return bad(name, "expected press, got '" + args[0] + "'");
        // The release comes 100 ms later from World::run_timers, so the
        // control command returns at once.
        world.gpio.set_level(SimLine::kStartButton, true, now);
        f.button_release_at_us.store(now + 100'000);
        return Status::ok();
    }
    if (name == "hid.unplug" || name == "hid.replug") {
        if (Status s = none(); !s) return s;
        f.hid_unplugged.store(name == "hid.unplug");
        f.hid_plug_serial.fetch_add(1);
        return Status::ok();
    }
    std::string known;
    for (const FaultInfo& i : kCatalogue) known += (known.empty() ? "" : ", ") + std::string(i.name);
    return Status(StatusCode::kInvalidArgument,
                  "unknown fault '" + std::string(name) + "' (known: " + known + ")");
}

Status split_fault_text(std::string_view text, std::string& name, std::vector<std::string>& args) {
    name.clear();
    args.clear();
    std::string word;
    bool first = true;
    auto flush = [&] {
        if (word.empty()) return;
        if (first) {
            name = word;
            first = false;
        } else {
            args.push_back(word);
        }
        word.clear();
    };
    for (const char c : text) {
        if (c == ' ' || c == '\t' || (c == '=' && first))
            flush();
        else
            word.push_back(c);
    }
    flush();
    if (name.empty())
        return Status(StatusCode::kInvalidArgument, "empty fault: expected NAME [ARGS] or NAME=ARGS");
    return Status::ok();
}

std::vector<std::string> describe_faults(const World& world) {
    const Faults& f = world.faults;
    const auto now = drivers::monotonic_now_us();
    const auto stall = f.camera_stall_until_us.load();
    return {
        "can.drop " + std::to_string(f.can_drop_pct.load()),
        "can.delay " + std::to_string(f.can_delay_ms.load()),
        std::string("drive.heartbeat_stop ") + (f.drive_heartbeat_stop.load() ? "on" : "off"),
        "drive.fault " + std::to_string(f.drive_fault_code.load()) + " (raised " +
            std::to_string(f.drive_fault_serial.load()) + " times)",
        std::string("drive.stall ") + (f.drive_stall.load() ? "on" : "off"),
        std::string("modbus.timeout ") + (f.modbus_timeout.load() ? "on" : "off"),
        "modbus.crc_errors " + std::to_string(f.modbus_crc_errors_pct.load()),
        "modbus.exception " + std::to_string(f.modbus_exception_code.load()),
        std::string("light.overtemp ") + (f.light_overtemp.load() ? "on" : "off"),
        "camera.drop " + std::to_string(f.camera_drop_pct.load()),
        "camera.timestamp_jitter " + std::to_string(f.camera_timestamp_jitter_us.load()),
        "camera.stall " + std::to_string(stall > now ? (stall - now) / 1000 : 0) + " ms left",
        std::string("gpio.estop ") + (world.gpio.level(SimLine::kEstop) ? "on" : "off"),
        std::string("hid ") + (f.hid_unplugged.load() ? "unplugged" : "plugged"),
    };
}

}  // namespace emask::sim
