#include "emask/firmware/config/board_config_json.hpp"

#include <limits>
#include <type_traits>

#include "resolve.hpp"

namespace emask::firmware {
namespace {

using drivers::Status;
using drivers::StatusCode;
using nlohmann::json;
namespace mb = protocol::modbus;

json sensor_json(const CameraSensorConfig& s) {
    return {{"url", s.url},
            {"width_px", s.width_px},
            {"height_px", s.height_px},
            {"format", drivers::to_string(s.format)},
            {"readout_us", s.readout_us},
            {"buffer_count", s.buffer_count}};
}

json mode_json(const CameraModeConfig& m) {
    json j = {{"frame_duration_us", m.frame_duration_us},
              {"exposure_us", nullptr},
              {"analogue_gain", nullptr},
              {"roi", nullptr}};
    if (m.exposure_us) j["exposure_us"] = *m.exposure_us;
    if (m.analogue_gain) j["analogue_gain"] = *m.analogue_gain;
    if (m.roi)
        j["roi"] = {{"x_px", m.roi->x_px},
                    {"y_px", m.roi->y_px},
                    {"width_px", m.roi->width_px},
                    {"height_px", m.roi->height_px}};
    return j;
}

// Reads dotted keys out of the JSON form; keeps the first error.
class JsonIn {
public:
    JsonIn(const json& root, std::string what) : root_(root), what_(std::move(what)) {}
    const Status& status() const { return error_; }
    bool ok() const { return error_.is_ok(); }

    const json* find(const std::string& key) const {
        const json* j = &root_;
        std::size_t start = 0;
        while (true) {
            const std::size_t dot = key.find('.', start);
            const std::string part =
                key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
            if (!j->is_object()) return nullptr;
            auto it = j->find(part);
            if (it == j->end()) return nullptr;
            j = &*it;
            if (dot == std::string::npos) return j;
            start = dot + 1;
        }
    }
    bool is_null(const std::string& key) const {
        const json* j = find(key);
        return j == nullptr || j->is_null();
    }
    void fail(const std::string& key, const std::string& why) {
        if (error_.is_ok()) error_ = Status(StatusCode::kInvalidArgument, what_ + ": " + key + ": " + why);
    }
    void fail(const Status& s) {
        if (error_.is_ok() && !s.is_ok()) error_ = Status(s.code(), what_ + ": " + s.message());
    }

    template <typename T>
    void get(const std::string& key, T& out) {
        const json* j = find(key);
        if (j == nullptr) return fail(key, "missing");
        if constexpr (std::is_same_v<T, bool>) {
            if (!j->is_boolean()) return fail(key, "must be true or false");
            out = j->get<bool>();
        } else if constexpr (std::is_same_v<T, std::string>) {
            if (!j->is_string()) return fail(key, "must be a string");
            out = j->get<std::string>();
        } else if constexpr (std::is_floating_point_v<T>) {
            if (!j->is_number()) return fail(key, "must be a number");
            out = j->get<T>();
        } else {
            static_assert(std::is_integral_v<T>);
            if (!j->is_number_integer()) return fail(key, "must be an integer");
            const auto v = j->get<long long>();
            if (v < static_cast<long long>(std::numeric_limits<T>::min()) ||
                (v > 0 && static_cast<unsigned long long>(v) > std::numeric_limits<T>::max()))
                return fail(key, std::to_string(v) + " does not fit its type");
            out = static_cast<T>(v);
        }
    }
    // A key newer firmware added: absent in older records, which keep `out`.
    template <typename T>
    void get_if_present(const std::string& key, T& out) {
        if (find(key) != nullptr) get(key, out);
    }

    template <typename T>
    void get_optional(const std::string& key, std::optional<T>& out) {
        out.reset();
        if (is_null(key)) return;
        T v{};
        get(key, v);
        out = v;
    }

private:
    const json& root_;
    std::string what_;
    Status error_;
};

void read_sensor(JsonIn& in, const std::string& key, CameraSensorConfig& s, const std::string& file) {
    in.get(key + ".url", s.url);
    in.get(key + ".width_px", s.width_px);
    in.get(key + ".height_px", s.height_px);
    std::string format;
    in.get(key + ".format", format);
    if (auto f = drivers::pixel_format_from_string(format))
        s.format = *f;
    else if (in.ok())
        in.fail(key + ".format", "'" + format + "' is not a pixel format");
    in.get(key + ".readout_us", s.readout_us);
    in.get(key + ".buffer_count", s.buffer_count);
    if (!in.ok()) return;
    auto url = detail::parse_camera_url(s.url, file, key + ".url");
    if (!url) return in.fail(url.status());
    s.device = *url;
}

void read_mode(JsonIn& in, const std::string& key, CameraModeConfig& m) {
    in.get(key + ".frame_duration_us", m.frame_duration_us);
    in.get_optional(key + ".exposure_us", m.exposure_us);
    in.get_optional(key + ".analogue_gain", m.analogue_gain);
    m.roi.reset();
    if (!in.is_null(key + ".roi")) {
        drivers::RectPx r;
        in.get(key + ".roi.x_px", r.x_px);
        in.get(key + ".roi.y_px", r.y_px);
        in.get(key + ".roi.width_px", r.width_px);
        in.get(key + ".roi.height_px", r.height_px);
        m.roi = r;
    }
}

}  // namespace

nlohmann::json board_config_to_json(const BoardConfig& c) {
    json j;
    j["format"] = "emask-board-config";
    j["version"] = kBoardConfigJsonVersion;
    j["file"] = c.file;
    j["name"] = c.name;
    j["description"] = c.description;
    j["simulated"] = c.simulated;
    j["camera"] = {{"tracking_camera", sensor_json(c.camera.tracking_camera)},
                   {"tracking", mode_json(c.camera.tracking)},
                   {"photo_shares_tracking_camera", c.camera.photo_shares_tracking_camera},
                   {"photo_camera", sensor_json(c.camera.photo_camera)},
                   {"scan", mode_json(c.camera.scan)}};
    json lines = json::object();
    for (drivers::GpioRole role : drivers::kAllGpioRoles) {
        const auto* l = c.gpio.lines.find(role);
        if (l == nullptr) continue;
        json line = {{"active_low", l->active_low},
                     {"bias", drivers::to_string(l->bias)},
                     {"debounce_us", l->debounce_us},
                     {"initial_active", nullptr}};
        if (l->line.offset)
            line["line"] = *l->line.offset;
        else
            line["line"] = l->line.name;
        if (l->initial_active) line["initial_active"] = *l->initial_active;
        lines[drivers::to_string(role)] = line;
    }
    j["gpio"] = {{"chip", c.gpio.chip_url}, {"consumer", c.gpio.lines.consumer}, {"lines", lines}};
    const auto& light = c.modbus.light;
    j["modbus"] = {{"url", c.modbus.url},
                   {"timeout_ms", light.timeout_ms},
                   {"attempts", light.attempts},
                   {"connect_timeout_ms", c.modbus.options.connect_timeout_ms},
                   {"watchdog_ms", light.watchdog_timeout_ms},
                   {"watchdog_feed_ms", light.watchdog_feed_period_ms}};
    const auto& t = c.can.turntable;
    j["can"] = {{"url", c.can.url},
                {"drive_node", t.node_id},
                {"master_node", t.master_node_id},
                {"counts_per_turn", t.counts_per_turn},
                {"position_wraps_per_turn", t.position_wraps_per_turn},
                {"sync_period_us", t.sync_period_us},
                {"drive_heartbeat_ms", t.drive_heartbeat_ms},
                {"heartbeat_timeout_ms", t.heartbeat_timeout_ms},
                {"pdo_timeout_us", t.pdo_timeout_us},
                {"angle_max_extrapolation_us", t.max_extrapolation_us},
                {"angle_max_gap_us", t.max_gap_us},
                {"master_heartbeat_ms", t.master_heartbeat_ms},
                {"master_timeout_ms", t.master_timeout_ms},
                {"sdo_timeout_ms", t.sdo_timeout_ms},
                {"boot_timeout_ms", t.boot_timeout_ms},
                {"homing_method", t.homing_method},
                {"homing_speed_deg_per_s", t.homing_speed_deg_per_s},
                {"homing_zero_speed_deg_per_s", t.homing_zero_speed_deg_per_s},
                {"homing_timeout_ms", t.homing_timeout_ms},
                {"profile_velocity_deg_per_s", t.profile_velocity_deg_per_s},
                {"max_velocity_deg_per_s", t.max_velocity_deg_per_s},
                {"acceleration_deg_per_s2", t.acceleration_deg_per_s2}};
    j["usb"] = {{"hid", c.usb.url}};
    j["storage"] = {{"path", c.storage.path},
                    {"max_bytes", c.storage.max_bytes},
                    {"max_sessions", c.storage.max_sessions},
                    {"min_free_bytes", c.storage.min_free_bytes}};
    j["daemon"] = {{"realtime_priority", c.daemon.realtime_priority}};
    json intensity = json::object();
    for (auto ch : mb::kAllLightChannels)
        intensity[mb::to_string(ch)] = c.limits.max_intensity_permille[mb::index_of(ch)];
    j["limits"] = {{"max_intensity_permille", intensity},
                   {"max_strobe_duty_permille", c.limits.max_strobe_duty_permille},
                   {"max_turntable_speed_deg_per_s", c.limits.max_turntable_speed_deg_per_s},
                   {"max_turntable_accel_deg_per_s2", c.limits.max_turntable_accel_deg_per_s2},
                   {"estop_reaction_ms", c.limits.estop_reaction_ms}};
    const auto& cal = c.calibration;
    j["calibration"] = {{"slit_x_px", cal.slit_x_px},
                        {"slit_width_px", cal.slit_width_px},
                        {"principal_y_px", cal.principal_y_px},
                        {"px_per_mm", cal.px_per_mm},
                        {"camera_distance_mm", cal.camera_distance_mm},
                        {"camera_height_mm", cal.camera_height_mm},
                        {"camera_tilt_deg", cal.camera_tilt_deg},
                        {"panorama_columns", cal.panorama_columns},
                        {"scan_margin_deg", cal.scan_margin_deg},
                        {"scan_speed_deg_per_s", cal.scan_speed_deg_per_s},
                        {"scan_accel_deg_per_s2", cal.scan_accel_deg_per_s2}};
    return j;
}

drivers::Expected<BoardConfig> board_config_from_json(const nlohmann::json& j, const std::string& what) {
    JsonIn in(j, what);
    std::string format;
    int version = 0;
    in.get("format", format);
    in.get("version", version);
    if (!in.ok()) return in.status();
    if (format != "emask-board-config")
        return Status(StatusCode::kInvalidArgument,
                      what + ": format: '" + format + "' is not emask-board-config");
    if (version != kBoardConfigJsonVersion)
        return Status(StatusCode::kInvalidArgument, what + ": version: " + std::to_string(version) +
                                                        " is not " + std::to_string(kBoardConfigJsonVersion));
    BoardConfig c;
    in.get("file", c.file);
    in.get("name", c.name);
    in.get("description", c.description);
    in.get("simulated", c.simulated);
    const std::string& f = c.file;

    read_sensor(in, "camera.tracking_camera", c.camera.tracking_camera, f);
    read_mode(in, "camera.tracking", c.camera.tracking);
    in.get("camera.photo_shares_tracking_camera", c.camera.photo_shares_tracking_camera);
    read_sensor(in, "camera.photo_camera", c.camera.photo_camera, f);
    read_mode(in, "camera.scan", c.camera.scan);

    in.get("gpio.chip", c.gpio.chip_url);
    in.get("gpio.consumer", c.gpio.lines.consumer);
    for (drivers::GpioRole role : drivers::kAllGpioRoles) {
        const std::string key = std::string("gpio.lines.") + drivers::to_string(role);
        if (in.is_null(key)) continue;
        drivers::GpioLineConfig l;
        const json* line = in.find(key + ".line");
        if (line != nullptr && line->is_number_integer()) {
            in.get(key + ".line", l.line.offset.emplace());
        } else {
            in.get(key + ".line", l.line.name);
        }
        in.get(key + ".active_low", l.active_low);
        std::string bias;
        in.get(key + ".bias", bias);
        if (auto b = drivers::gpio_bias_from_string(bias))
            l.bias = *b;
        else if (in.ok())
            in.fail(key + ".bias", "'" + bias + "' is not a bias");
        in.get(key + ".debounce_us", l.debounce_us);
        in.get_optional(key + ".initial_active", l.initial_active);
        c.gpio.lines.set(role, l);
    }

    in.get("modbus.url", c.modbus.url);
    in.get("modbus.timeout_ms", c.modbus.light.timeout_ms);
    in.get("modbus.attempts", c.modbus.light.attempts);
    in.get("modbus.connect_timeout_ms", c.modbus.options.connect_timeout_ms);
    in.get("modbus.watchdog_ms", c.modbus.light.watchdog_timeout_ms);
    in.get("modbus.watchdog_feed_ms", c.modbus.light.watchdog_feed_period_ms);

    auto& t = c.can.turntable;
    in.get("can.url", c.can.url);
    in.get("can.drive_node", t.node_id);
    in.get("can.master_node", t.master_node_id);
    in.get("can.counts_per_turn", t.counts_per_turn);
    in.get("can.position_wraps_per_turn", t.position_wraps_per_turn);
    in.get("can.sync_period_us", t.sync_period_us);
    in.get("can.drive_heartbeat_ms", t.drive_heartbeat_ms);
    in.get("can.heartbeat_timeout_ms", t.heartbeat_timeout_ms);
    in.get("can.pdo_timeout_us", t.pdo_timeout_us);
    in.get_if_present("can.angle_max_extrapolation_us", t.max_extrapolation_us);
    in.get_if_present("can.angle_max_gap_us", t.max_gap_us);
    in.get("can.master_heartbeat_ms", t.master_heartbeat_ms);
    in.get("can.master_timeout_ms", t.master_timeout_ms);
    in.get("can.sdo_timeout_ms", t.sdo_timeout_ms);
    in.get("can.boot_timeout_ms", t.boot_timeout_ms);
    in.get("can.homing_method", t.homing_method);
    in.get("can.homing_speed_deg_per_s", t.homing_speed_deg_per_s);
    in.get("can.homing_zero_speed_deg_per_s", t.homing_zero_speed_deg_per_s);
    in.get("can.homing_timeout_ms", t.homing_timeout_ms);
    in.get("can.profile_velocity_deg_per_s", t.profile_velocity_deg_per_s);
    in.get("can.max_velocity_deg_per_s", t.max_velocity_deg_per_s);
    in.get("can.acceleration_deg_per_s2", t.acceleration_deg_per_s2);

    in.get("usb.hid", c.usb.url);
    in.get("storage.path", c.storage.path);
    in.get("storage.max_bytes", c.storage.max_bytes);
    in.get("storage.max_sessions", c.storage.max_sessions);
    in.get("storage.min_free_bytes", c.storage.min_free_bytes);
    in.get_if_present("daemon.realtime_priority", c.daemon.realtime_priority);

    for (auto ch : mb::kAllLightChannels)
        in.get(std::string("limits.max_intensity_permille.") + mb::to_string(ch),
               c.limits.max_intensity_permille[mb::index_of(ch)]);
    in.get("limits.max_strobe_duty_permille", c.limits.max_strobe_duty_permille);
    in.get("limits.max_turntable_speed_deg_per_s", c.limits.max_turntable_speed_deg_per_s);
    in.get("limits.max_turntable_accel_deg_per_s2", c.limits.max_turntable_accel_deg_per_s2);
    in.get("limits.estop_reaction_ms", c.limits.estop_reaction_ms);

    auto& cal = c.calibration;
    in.get("calibration.slit_x_px", cal.slit_x_px);
    in.get("calibration.slit_width_px", cal.slit_width_px);
    in.get("calibration.principal_y_px", cal.principal_y_px);
    in.get("calibration.px_per_mm", cal.px_per_mm);
    in.get("calibration.camera_distance_mm", cal.camera_distance_mm);
    in.get("calibration.camera_height_mm", cal.camera_height_mm);
    in.get("calibration.camera_tilt_deg", cal.camera_tilt_deg);
    in.get("calibration.panorama_columns", cal.panorama_columns);
    in.get("calibration.scan_margin_deg", cal.scan_margin_deg);
    in.get("calibration.scan_speed_deg_per_s", cal.scan_speed_deg_per_s);
    in.get("calibration.scan_accel_deg_per_s2", cal.scan_accel_deg_per_s2);
    if (!in.ok()) return in.status();

    // Rebuild the parsed forms from the URLs, exactly as the TOML reader does.
    auto chip = detail::parse_url_with_schemes(c.gpio.chip_url, f, "gpio.chip", {"gpiod", "simgpio"},
                                               "gpiod:CHIP or simgpio:PATH");
    if (!chip) return Status(chip.status().code(), what + ": " + chip.status().message());
    c.gpio.chip = *chip;
    auto bus = detail::parse_url_with_schemes(c.can.url, f, "can.bus", {"socketcan", "simcan"},
                                              "socketcan:IFACE or simcan:PATH");
    if (!bus) return Status(bus.status().code(), what + ": " + bus.status().message());
    c.can.bus = *bus;
    auto link = drivers::parse_modbus_url(c.modbus.url, what + ": " + f + ": modbus.link");
    if (!link) return link.status();
    c.modbus.link = *link;
    auto usb = detail::parse_device_hid_url(c.usb.url, f, "usb.hid");
    if (!usb) return Status(usb.status().code(), what + ": " + usb.status().message());
    c.usb = *usb;
    if (Status s = validate_board_config(c); !s) return Status(s.code(), what + ": " + s.message());
    return c;
}

}  // namespace emask::firmware
