// Reading boards/<board>/board.toml into a BoardConfig (docs/firmware-config.md
// lists every key). Reading and range checks are here; the cross-field checks
// are in validate.cpp, because a config read back from JSON needs them too.
#include "emask/firmware/board_config.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "emask/drivers/hid_url.hpp"
#include "resolve.hpp"
#include "toml_reader.hpp"

namespace emask::firmware {
namespace {

using detail::TomlReader;
using drivers::Status;
using drivers::StatusCode;

constexpr long long kMaxSensorPx = 16384;

void read_sensor(TomlReader& r, const std::string& table, CameraSensorConfig& s) {
    r.read_string(table + ".device", s.url, true);
    if (!s.url.empty()) {
        s.url = detail::resolve_url_path(s.url, r.base_dir());
        auto url = detail::parse_camera_url(s.url, r.file(), table + ".device");
        if (url)
            s.device = *url;
        else
            r.fail(url.status());
    }
    r.read_uint(table + ".width_px", s.width_px, 16, kMaxSensorPx, true);
    r.read_uint(table + ".height_px", s.height_px, 16, kMaxSensorPx, true);
    std::string format;
    r.read_string(table + ".format", format, false);
    if (!format.empty()) {
        if (auto f = drivers::pixel_format_from_string(format))
            s.format = *f;
        else
            r.fail(table + ".format",
                   "'" + format + "' is not one of mono8, mono16, rgb888, bgr888, yuyv, yuv420, nv12");
    }
    r.read_uint(table + ".readout_us", s.readout_us, 0, 1'000'000);
    r.read_uint(table + ".buffer_count", s.buffer_count, 2, 16);
}

void read_mode(TomlReader& r, const std::string& table, CameraModeConfig& m) {
    const std::string rate_key = table + ".frame_rate_hz";
    if (r.has(rate_key)) {
        double rate_hz = 0;
        r.read_double(rate_key, rate_hz, 1.0, 10'000.0, false);
        if (rate_hz > 0) m.frame_duration_us = static_cast<std::uint32_t>(std::lround(1e6 / rate_hz));
    }
    r.read_optional_uint(table + ".exposure_us", m.exposure_us, 1, 10'000'000);
    if (r.has(table + ".analogue_gain")) {
        double gain = 1.0;
        r.read_double(table + ".analogue_gain", gain, 1.0, 64.0, false);
        m.analogue_gain = gain;
    }
    const std::string roi = table + ".roi";
    if (r.has(roi)) {
        if (!r.node(roi)->is_table()) return r.fail(roi, "must be a table {x_px, y_px, width_px, height_px}");
        drivers::RectPx rect;
        long long x = 0, y = 0;
        r.read_int(roi + ".x_px", x, 0, kMaxSensorPx - 1, true);
        r.read_int(roi + ".y_px", y, 0, kMaxSensorPx - 1, true);
        rect.x_px = static_cast<std::int32_t>(x);
        rect.y_px = static_cast<std::int32_t>(y);
        r.read_uint(roi + ".width_px", rect.width_px, 16, kMaxSensorPx, true);
        r.read_uint(roi + ".height_px", rect.height_px, 16, kMaxSensorPx, true);
        m.roi = rect;
    }
}

void read_camera(TomlReader& r, BoardCameraConfig& c) {
    read_sensor(r, "camera", c.tracking_camera);
    read_mode(r, "camera.tracking", c.tracking);
    read_mode(r, "camera.scan", c.scan);
    c.photo_shares_tracking_camera = !r.has("camera.photo");
    if (c.photo_shares_tracking_camera) {
        c.photo_camera = c.tracking_camera;
    } else if (!r.node("camera.photo")->is_table()) {
        r.fail("camera.photo", "must be a table (the photo camera), or absent to use [camera] for photos");
    } else {
        read_sensor(r, "camera.photo", c.photo_camera);
    }
}

void read_gpio_line(TomlReader& r, const std::string& key, drivers::GpioRole role, drivers::GpioConfig& out) {
    const toml::node* n = r.node(key);
    if (n == nullptr) return;  // mandatory roles are checked by validate_gpio_config
    drivers::GpioLineConfig line;
    auto set_ref = [&](const toml::node& v, const std::string& k) {
        if (const auto* s = v.as_string()) {
            auto ref = drivers::parse_gpio_line(s->get(), r.file() + ": " + k);
            if (!ref) return r.fail(ref.status());
            line.line = *ref;
        } else if (const auto* i = v.as_integer()) {
            if (i->get() < 0 || i->get() > 65535)
                return r.fail(k, std::to_string(i->get()) + " is outside 0..65535");
            line.line.offset = static_cast<std::uint32_t>(i->get());
        } else {
            r.fail(k, "must be a line name (as gpioinfo shows it, e.g. \"GPIO17\") or an offset");
        }
    };
    if (n->is_table()) {
        const std::string line_key = key + ".line";
        const toml::node* l = r.node(line_key);
        if (l == nullptr)
            r.fail(line_key, "missing (the line name or offset)");
        else
            set_ref(*l, line_key);
        r.read_bool(key + ".active_low", line.active_low);
        std::string bias;
        r.read_string(key + ".bias", bias, false);
        if (!bias.empty()) {
            if (auto b = drivers::gpio_bias_from_string(bias))
                line.bias = *b;
            else
                r.fail(key + ".bias", "'" + bias + "' is not one of as-is, disabled, pull-up, pull-down");
        }
        r.read_uint(key + ".debounce_us", line.debounce_us, 0, 1'000'000);
        if (r.has(key + ".initial_active")) {
            bool initial = false;
            r.read_bool(key + ".initial_active", initial);
            line.initial_active = initial;
        }
    } else {
        set_ref(*n, key);
    }
    out.set(role, std::move(line));
}

void read_gpio(TomlReader& r, BoardGpioConfig& g) {
    r.read_string("gpio.chip", g.chip_url, true);
    if (!g.chip_url.empty()) {
        g.chip_url = detail::resolve_url_path(g.chip_url, r.base_dir());
        auto url = detail::parse_url_with_schemes(g.chip_url, r.file(), "gpio.chip", {"gpiod", "simgpio"},
                                                  "gpiod:CHIP (name, label or path) or simgpio:PATH");
        if (url)
            g.chip = *url;
        else
            r.fail(url.status());
    }
    g.lines.consumer = "emaskd";
    r.read_string("gpio.consumer", g.lines.consumer, false);
    for (drivers::GpioRole role : drivers::kAllGpioRoles)
        read_gpio_line(r, std::string("gpio.lines.") + drivers::to_string(role), role, g.lines);
}

void read_modbus(TomlReader& r, BoardModbusConfig& m) {
    std::string link;
    r.read_string("modbus.link", link, true);
    long long slave = 0;  // 0: not given
    r.read_int("modbus.slave_id", slave, 1, 247, false);
    std::string format = "8N1";
    r.read_string("modbus.format", format, false);
    bool rs485 = false;
    r.read_bool("modbus.rs485", rs485);
    r.read_uint("modbus.timeout_ms", m.light.timeout_ms, 1, 60'000);
    r.read_uint("modbus.attempts", m.light.attempts, 1, 10);
    r.read_uint("modbus.connect_timeout_ms", m.options.connect_timeout_ms, 1, 60'000);
    r.read_uint("modbus.watchdog_ms", m.light.watchdog_timeout_ms, 10, 60'000);
    r.read_uint("modbus.watchdog_feed_ms", m.light.watchdog_feed_period_ms, 0, 60'000);
    if (link.empty()) return;
    auto completed = detail::complete_modbus_url(detail::resolve_url_path(link, r.base_dir()), r.file(),
                                                 slave, format, rs485);
    if (!completed) return r.fail(completed.status());
    m.url = *completed;
    auto parsed = drivers::parse_modbus_url(m.url, r.file() + ": modbus.link");
    if (!parsed) return r.fail(parsed.status());
    m.link = *parsed;
}

void read_can(TomlReader& r, BoardCanConfig& c) {
    r.read_string("can.bus", c.url, true);
    if (!c.url.empty()) {
        c.url = detail::resolve_url_path(c.url, r.base_dir());
        auto url = detail::parse_url_with_schemes(c.url, r.file(), "can.bus", {"socketcan", "simcan"},
                                                  "socketcan:IFACE or simcan:PATH");
        if (url)
            c.bus = *url;
        else
            r.fail(url.status());
    }
    drivers::TurntableConfig& t = c.turntable;
    r.read_uint("can.drive_node", t.node_id, 1, 127);
    r.read_uint("can.master_node", t.master_node_id, 1, 127);
    r.read_uint("can.counts_per_turn", t.counts_per_turn, 360, 1LL << 30);
    r.read_bool("can.position_wraps_per_turn", t.position_wraps_per_turn);
    r.read_uint("can.sync_period_us", t.sync_period_us, 1000, 1'000'000);
    r.read_uint("can.drive_heartbeat_ms", t.drive_heartbeat_ms, 1, 10'000);
    r.read_uint("can.heartbeat_timeout_ms", t.heartbeat_timeout_ms, 2, 60'000);
    r.read_uint("can.pdo_timeout_us", t.pdo_timeout_us, 0, 10'000'000);
    r.read_uint("can.angle_max_extrapolation_us", t.max_extrapolation_us, 0, 10'000'000);
    r.read_uint("can.angle_max_gap_us", t.max_gap_us, 0, 10'000'000);
    r.read_uint("can.master_heartbeat_ms", t.master_heartbeat_ms, 0, 10'000);
    r.read_uint("can.master_timeout_ms", t.master_timeout_ms, 0, 60'000);
    r.read_uint("can.sdo_timeout_ms", t.sdo_timeout_ms, 1, 10'000);
    r.read_uint("can.boot_timeout_ms", t.boot_timeout_ms, 1, 120'000);
    long long method = t.homing_method;
    r.read_int("can.homing_method", method, -128, 127, false);
    t.homing_method = static_cast<std::int8_t>(method);
    r.read_double("can.homing_speed_deg_per_s", t.homing_speed_deg_per_s, 0.01, 720, false);
    r.read_double("can.homing_zero_speed_deg_per_s", t.homing_zero_speed_deg_per_s, 0.01, 720, false);
    r.read_uint("can.homing_timeout_ms", t.homing_timeout_ms, 1, 600'000);
    r.read_double("can.profile_velocity_deg_per_s", t.profile_velocity_deg_per_s, 0.01, 720, false);
}

void read_usb(TomlReader& r, BoardUsbConfig& u) {
    r.read_string("usb.hid", u.url, true);
    if (u.url.empty()) return;
    u.url = detail::resolve_url_path(u.url, r.base_dir());
    auto parsed = detail::parse_device_hid_url(u.url, r.file(), "usb.hid");
    if (!parsed) return r.fail(parsed.status());
    u = *parsed;
}

void read_storage(TomlReader& r, BoardStorageConfig& s) {
    r.read_string("storage.path", s.path, true);
    if (!s.path.empty()) s.path = detail::resolve_path(s.path, r.base_dir());
    long long max_mb = 0;
    r.read_int("storage.max_mb", max_mb, 1, 16LL << 20, true);
    s.max_bytes = static_cast<std::uint64_t>(max_mb) << 20;
    r.read_uint("storage.max_sessions", s.max_sessions, 1, 1'000'000);
    long long min_free_mb = static_cast<long long>(s.min_free_bytes >> 20);
    r.read_int("storage.min_free_mb", min_free_mb, 0, 1LL << 20, false);
    s.min_free_bytes = static_cast<std::uint64_t>(min_free_mb) << 20;
}

void read_daemon(TomlReader& r, BoardDaemonConfig& d) {
    r.read_uint("daemon.realtime_priority", d.realtime_priority, 0, 99);
}

void read_limits(TomlReader& r, BoardLimits& l) {
    const std::string key = "limits.max_intensity_permille";
    const toml::node* n = r.node(key);
    if (n == nullptr) {
        r.fail(key, "missing (0..1000 for every channel, or a table {coax, photo, line})");
    } else if (n->is_table()) {
        for (auto channel : protocol::modbus::kAllLightChannels)
            r.read_uint(key + "." + protocol::modbus::to_string(channel),
                        l.max_intensity_permille[protocol::modbus::index_of(channel)], 0, 1000, true);
    } else {
        std::uint16_t all = 0;
        r.read_uint(key, all, 0, 1000, true);
        l.max_intensity_permille.fill(all);
    }
    r.read_uint("limits.max_strobe_duty_permille", l.max_strobe_duty_permille, 0, 1000, true);
    r.read_double("limits.max_turntable_speed_deg_per_s", l.max_turntable_speed_deg_per_s, 0.1, 720, true);
    r.read_double("limits.max_turntable_accel_deg_per_s2", l.max_turntable_accel_deg_per_s2, 0.1, 3600, true);
    r.read_uint("limits.estop_reaction_ms", l.estop_reaction_ms, 1, 1000);
}

void read_calibration(TomlReader& r, BoardCalibration& c, const CameraSensorConfig& photo) {
    const double max_px = static_cast<double>(kMaxSensorPx);
    r.read_double("calibration.slit_x_px", c.slit_x_px, 0, max_px, true);
    r.read_double("calibration.slit_width_px", c.slit_width_px, 1, 256, false);
    c.principal_y_px = photo.height_px > 0 ? (photo.height_px - 1) / 2.0 : 0.0;
    r.read_double("calibration.principal_y_px", c.principal_y_px, 0, max_px, false);
    r.read_double("calibration.px_per_mm", c.px_per_mm, 0.01, 1000, true);
    r.read_double("calibration.camera_distance_mm", c.camera_distance_mm, 100, 100'000, true);
    r.read_double("calibration.camera_height_mm", c.camera_height_mm, -10'000, 10'000, false);
    r.read_double("calibration.camera_tilt_deg", c.camera_tilt_deg, -45, 45, false);
    r.read_uint("calibration.panorama_columns", c.panorama_columns, 64, 65'536);
    r.read_double("calibration.scan_margin_deg", c.scan_margin_deg, 0, 180, false);
    r.read_double("calibration.scan_speed_deg_per_s", c.scan_speed_deg_per_s, 0.1, 720, false);
    r.read_double("calibration.scan_accel_deg_per_s2", c.scan_accel_deg_per_s2, 0.1, 3600, false);
}

}  // namespace

double scan_ramp_deg(const BoardCalibration& c) noexcept {
    return c.scan_speed_deg_per_s * c.scan_speed_deg_per_s / (2.0 * c.scan_accel_deg_per_s2);
}

drivers::Expected<BoardConfig> parse_board_config(std::string_view toml_text, const std::string& file) {
    toml::table root;
    try {
        root = toml::parse(toml_text, file);
    } catch (const toml::parse_error& e) {
        const auto& where = e.source().begin;
        return Status(StatusCode::kInvalidArgument, file + ":" + std::to_string(where.line) + ":" +
                                                        std::to_string(where.column) + ": " +
                                                        std::string(e.description()));
    }
    const std::filesystem::path base = std::filesystem::absolute(file).parent_path();
    TomlReader r(root, file, base);
    BoardConfig c;
    c.file = file;
    r.read_string("board.name", c.name, true);
    r.read_string("board.description", c.description, false);
    read_camera(r, c.camera);
    read_gpio(r, c.gpio);
    read_modbus(r, c.modbus);
    read_limits(r, c.limits);
    read_can(r, c.can);
    read_usb(r, c.usb);
    read_storage(r, c.storage);
    read_daemon(r, c.daemon);
    read_calibration(r, c.calibration, c.camera.photo_camera);
    c.simulated = r.has("sim");
    r.mark_opaque("sim");  // emask-sim's own table (tests/sim/app/sim_config.cpp checks it)
    if (Status s = r.finish(); !s) return s;
    if (c.name.empty()) return detail::key_error(file, "board.name", "must not be empty");
    // The motion limits are the drive's limits too: the drive refuses what the
    // supervisor would refuse, should a command ever slip past it.
    c.can.turntable.max_velocity_deg_per_s = c.limits.max_turntable_speed_deg_per_s;
    c.can.turntable.acceleration_deg_per_s2 = c.limits.max_turntable_accel_deg_per_s2;
    if (!r.has("can.profile_velocity_deg_per_s"))
        c.can.turntable.profile_velocity_deg_per_s =
            std::min(c.can.turntable.profile_velocity_deg_per_s, c.limits.max_turntable_speed_deg_per_s);
    if (Status s = validate_board_config(c); !s) return s;
    return c;
}

drivers::Expected<BoardConfig> load_board_config(const std::string& path) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec))
        return Status(StatusCode::kNotFound, path + ": no such board file (see boards/*/board.toml)");
    if (std::filesystem::is_directory(path, ec))
        return Status(StatusCode::kInvalidArgument, path + ": is a folder, not a board file");
    std::ifstream in(path, std::ios::binary);
    if (!in) return Status::from_errno(errno, path + ": cannot read the board file");
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad()) return Status::from_errno(errno, path + ": cannot read the board file");
    return parse_board_config(text.str(), path);
}

namespace {

// A mode's ROI is read out unscaled: the image is the crop (a tracker wants
// the sensor's own pixels, and a smaller image is what buys the frame rate).
void apply_roi_size(drivers::CameraConfig& c) {
    if (!c.roi) return;
    c.width_px = c.roi->width_px;
    c.height_px = c.roi->height_px;
}

}  // namespace

drivers::CameraConfig tracking_camera_config(const BoardConfig& config) {
    const CameraSensorConfig& s = config.camera.tracking_camera;
    const CameraModeConfig& m = config.camera.tracking;
    drivers::CameraConfig c;
    c.width_px = s.width_px;
    c.height_px = s.height_px;
    c.format = s.format;
    c.buffer_count = s.buffer_count;
    c.readout_us = s.readout_us;
    c.frame_duration_us = m.frame_duration_us;
    c.exposure_us = m.exposure_us;
    if (m.analogue_gain) c.analogue_gain = static_cast<float>(*m.analogue_gain);
    c.roi = m.roi;
    apply_roi_size(c);
    return c;
}

drivers::CameraConfig scan_camera_config(const BoardConfig& config) {
    const CameraSensorConfig& s = config.camera.photo_camera;
    const CameraModeConfig& m = config.camera.scan;
    drivers::CameraConfig c;
    c.width_px = s.width_px;
    c.height_px = s.height_px;
    c.format = s.format;
    c.buffer_count = s.buffer_count;
    c.readout_us = s.readout_us;
    c.frame_duration_us = m.frame_duration_us;
    c.exposure_us = m.exposure_us;
    if (m.analogue_gain) c.analogue_gain = static_cast<float>(*m.analogue_gain);
    c.roi = m.roi;
    apply_roi_size(c);
    return c;
}

}  // namespace emask::firmware
