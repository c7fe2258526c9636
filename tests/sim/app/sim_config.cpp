#include "sim_config.hpp"

#include <arpa/inet.h>

#include <toml++/toml.h>
#include <charconv>
#include <cstdlib>
#include <filesystem>

namespace emask::sim::app {
namespace {

using drivers::Status;
using drivers::StatusCode;

Status invalid(const std::string& file, std::string_view key, const std::string& why) {
    return Status(StatusCode::kInvalidArgument, file + ": " + std::string(key) + ": " + why);
}

// The value of `key` ("table.name") as a string, or an error naming it.
drivers::Expected<std::string> get_string(const toml::table& root, const std::string& file,
                                          std::string_view key, bool required) {
    const toml::node* node = root.at_path(key).node();
    if (node == nullptr) {
        if (required) return invalid(file, key, "missing");
        return std::string();
    }
    const auto* s = node->as_string();
    if (s == nullptr) return invalid(file, key, "must be a string");
    return expand_env(s->get(), file + ": " + std::string(key));
}

template <typename T>
Status get_number(const toml::table& root, const std::string& file, std::string_view key, T& out, double lo,
                  double hi) {
    const toml::node* node = root.at_path(key).node();
    if (node == nullptr) return Status::ok();  // keep the default
    double v = 0;
    if (const auto* i = node->as_integer())
        v = static_cast<double>(i->get());
    else if (const auto* f = node->as_floating_point())
        v = f->get();
    else
        return invalid(file, key, "must be a number");
    if (v < lo || v > hi)
        return invalid(file, key,
                       std::to_string(v) + " is outside " + std::to_string(lo) + ".." + std::to_string(hi));
    out = static_cast<T>(v);
    return Status::ok();
}

// "simcan:/x/can.sock" -> "/x/can.sock", checking the scheme.
drivers::Expected<std::string> sim_path(const std::string& url, std::string_view scheme,
                                        const std::string& file, std::string_view key,
                                        const std::filesystem::path& base) {
    const std::string prefix = std::string(scheme) + ":";
    if (url.rfind(prefix, 0) != 0)
        return invalid(
            file, key,
            "'" + url + "' is not a simulator URL (expected " + prefix + "PATH: is this a simulated board?)");
    std::string path = url.substr(prefix.size());
    if (scheme == "hidsock") {
        // hidsock:PATH[:64|1024]: the report size belongs to the ends, not to the link.
        const auto colon = path.rfind(':');
        if (colon != std::string::npos && colon > 0 && path.find('/', colon) == std::string::npos)
            path = path.substr(0, colon);
    }
    if (path.empty()) return invalid(file, key, "'" + url + "' has no path");
    return (base / path).lexically_normal().string();
}

}  // namespace

drivers::Expected<std::string> expand_env(std::string_view text, std::string_view what) {
    std::string out;
    std::size_t i = 0;
    while (i < text.size()) {
        if (text[i] != '$' || i + 1 >= text.size() || text[i + 1] != '{') {
            out.push_back(text[i++]);
            continue;
        }
        const std::size_t close = text.find('}', i + 2);
        if (close == std::string_view::npos)
            return Status(StatusCode::kInvalidArgument,
                          std::string(what) + ": unterminated ${ in '" + std::string(text) + "'");
        std::string_view inner = text.substr(i + 2, close - i - 2);
        std::string_view name = inner;
        std::optional<std::string_view> fallback;
        if (const auto dash = inner.find(":-"); dash != std::string_view::npos) {
            name = inner.substr(0, dash);
            fallback = inner.substr(dash + 2);
        }
        if (name.empty())
            return Status(StatusCode::kInvalidArgument, std::string(what) + ": empty variable name in ${}");
        const char* value = std::getenv(std::string(name).c_str());
        if (value != nullptr && *value != '\0')
            out += value;
        else if (fallback)
            out += *fallback;
        else
            return Status(StatusCode::kInvalidArgument,
                          std::string(what) + ": environment variable " + std::string(name) + " is not set");
        i = close + 1;
    }
    return out;
}

Status parse_tcp_endpoint(std::string_view text, std::string_view what, std::string& host,
                          std::uint16_t& port) {
    const auto colon = text.rfind(':');
    if (colon == std::string_view::npos || colon == 0)
        return Status(StatusCode::kInvalidArgument,
                      std::string(what) + ": expected HOST:PORT, got '" + std::string(text) + "'");
    const std::string h(text.substr(0, colon));
    in_addr addr{};
    if (::inet_pton(AF_INET, h.c_str(), &addr) != 1 || (ntohl(addr.s_addr) >> 24) != 127)
        return Status(StatusCode::kInvalidArgument,
                      std::string(what) + ": '" + h +
                          "' is not a loopback IPv4 address (the simulator serves loopback only)");
    unsigned p = 0;
    const std::string_view digits = text.substr(colon + 1);
    auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), p);
    if (digits.empty() || ec != std::errc() || end != digits.data() + digits.size() || p > 65535)
        return Status(StatusCode::kInvalidArgument,
                      std::string(what) + ": '" + std::string(digits) + "' is not a port 0..65535");
    host = h;
    port = static_cast<std::uint16_t>(p);
    return Status::ok();
}

drivers::Expected<SimConfig> load_sim_config(const std::string& board_file) {
    toml::table root;
    try {
        root = toml::parse_file(board_file);
    } catch (const toml::parse_error& e) {
        const auto& where = e.source().begin;
        if (!std::filesystem::exists(board_file))
            return Status(StatusCode::kNotFound, board_file + ": no such board file");
        return Status(StatusCode::kInvalidArgument, board_file + ":" + std::to_string(where.line) + ":" +
                                                        std::to_string(where.column) + ": " +
                                                        std::string(e.description()));
    }
    SimConfig c;
    c.board_file = board_file;
    const std::filesystem::path base = std::filesystem::absolute(board_file).parent_path();
    const std::string& f = board_file;

    // A device the simulator serves has its simulator scheme. A few may
    // instead name a real kernel device (the kernel-in-the-loop board,
    // boards/sim-kernel): the simulator then attaches to it (the drive on
    // socketcan:) or leaves it to the kernel (hidg:, v4l2:), and the URL is
    // kept in `kernel_out`.
    struct UrlKey {
        std::string_view key;
        std::string_view scheme;
        std::string* out;
        std::string_view kernel_scheme;  // "" = only the simulator scheme
        std::string* kernel_out;
    };
    const UrlKey urls[] = {
        {"can.bus", "simcan", &c.can_path, "socketcan", &c.can_kernel_url},
        {"gpio.chip", "simgpio", &c.gpio_path, "", nullptr},
        {"camera.device", "simcam", &c.camera_path, "v4l2", &c.camera_kernel_url},
        {"usb.hid", "hidsock", &c.hid_path, "hidg", &c.hid_kernel_url},
    };
    for (const UrlKey& u : urls) {
        auto url = get_string(root, f, u.key, true);
        if (!url) return url.status();
        if (!u.kernel_scheme.empty() && url->rfind(std::string(u.kernel_scheme) + ":", 0) == 0) {
            if (url->size() == u.kernel_scheme.size() + 1)
                return invalid(f, u.key, "'" + *url + "' names no device");
            *u.kernel_out = *url;
            continue;
        }
        auto path = sim_path(*url, u.scheme, f, u.key, base);
        if (!path) return path.status();
        *u.out = *path;
    }
    // [modbus].link = "rtu:PATH:BAUD": the simulator makes PATH a symlink to its pty.
    {
        auto link = get_string(root, f, "modbus.link", true);
        if (!link) return link.status();
        if (link->rfind("rtu:", 0) != 0)
            return invalid(f, "modbus.link", "'" + *link + "' must be rtu:PATH:BAUD on the simulated board");
        std::string rest = link->substr(4);
        const auto colon = rest.rfind(':');
        if (colon != std::string::npos && rest.find('/', colon) == std::string::npos) {
            unsigned baud = 0;
            const std::string digits = rest.substr(colon + 1);
            auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), baud);
            if (ec != std::errc() || end != digits.data() + digits.size() || baud == 0)
                return invalid(f, "modbus.link", "'" + digits + "' is not a baud rate");
            c.modbus_baud = baud;
            rest = rest.substr(0, colon);
        }
        c.modbus_rtu_link = (base / rest).lexically_normal().string();
    }
    if (Status s = get_number(root, f, "modbus.slave_id", c.modbus_slave_id, 1, 247); !s) return s;
    if (Status s = get_number(root, f, "can.drive_node", c.drive_node, 1, 127); !s) return s;
    if (Status s = get_number(root, f, "can.counts_per_turn", c.counts_per_turn, 360, 1U << 30); !s) return s;
    if (Status s = get_number(root, f, "camera.width_px", c.sensor_width_px, 16, 8192); !s) return s;
    if (Status s = get_number(root, f, "camera.height_px", c.sensor_height_px, 16, 8192); !s) return s;
    if (Status s = get_number(root, f, "calibration.slit_x_px", c.slit_x_px, 0, 8192); !s) return s;
    if (Status s = get_number(root, f, "calibration.principal_y_px", c.principal_y_px, 0, 8192); !s) return s;
    if (Status s = get_number(root, f, "calibration.px_per_mm", c.px_per_mm, 0.01, 1000); !s) return s;
    if (Status s = get_number(root, f, "calibration.camera_distance_mm", c.camera_distance_mm, 100, 100000);
        !s)
        return s;

    struct PathKey {
        std::string_view key;
        std::string* out;
    };
    const PathKey paths[] = {
        {"sim.ctl", &c.ctl_path},
        {"sim.endpoints_json", &c.endpoints_json},
        {"sim.truth_dir", &c.truth_dir},
        {"sim.rtu_path_file", &c.rtu_path_file},
        {"sim.subject_dir", &c.subject_dir},
        {"sim.can_log", &c.can_log},
    };
    for (const PathKey& p : paths) {
        auto v = get_string(root, f, p.key, false);
        if (!v) return v.status();
        if (!v->empty()) *p.out = (base / *v).lexically_normal().string();
    }
    if (c.ctl_path.empty()) return invalid(f, "sim.ctl", "missing (the control socket path)");
    for (auto [key, out] : {std::pair<std::string_view, std::string*>{"sim.performance", &c.performance},
                            {"sim.scene", &c.scene},
                            {"sim.hid_speed", &c.hid_speed}}) {
        auto v = get_string(root, f, key, false);
        if (!v) return v.status();
        if (!v->empty()) *out = *v;
    }
    if (c.scene != "auto" && c.scene != "scan" && c.scene != "tracking")
        return invalid(f, "sim.scene", "'" + c.scene + "' is not auto, scan or tracking");
    if (c.hid_speed != "full" && c.hid_speed != "high")
        return invalid(f, "sim.hid_speed", "'" + c.hid_speed + "' is not full or high");
    auto tcp = get_string(root, f, "sim.modbus_tcp", false);
    if (!tcp) return tcp.status();
    if (!tcp->empty())
        if (Status s = parse_tcp_endpoint(*tcp, f + ": sim.modbus_tcp", c.modbus_tcp_host, c.modbus_tcp_port);
            !s)
            return s;
    return c;
}

}  // namespace emask::sim::app
