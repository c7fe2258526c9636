// Cross-field checks of a BoardConfig, naming the board-file keys. Run after
// reading a board file and after reading a config back from JSON.
#include <cmath>
#include <cstdio>

#include "emask/firmware/board_config.hpp"
#include "toml_reader.hpp"

namespace emask::firmware {
namespace {

using detail::format_number;
using detail::key_error;
using drivers::Status;

// The frame rate a duration comes from, as the board file would write it ("30", "59.94").
std::string rate_text(std::uint32_t frame_duration_us) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4g", 1e6 / frame_duration_us);
    return buf;
}

Status check_mode(const std::string& file, const std::string& table, const CameraModeConfig& m,
                  const std::string& sensor_table, const CameraSensorConfig& s) {
    if (m.frame_duration_us == 0) return key_error(file, table + ".frame_rate_hz", "must be > 0");
    if (m.exposure_us && *m.exposure_us > m.frame_duration_us)
        return key_error(file, table + ".exposure_us",
                         std::to_string(*m.exposure_us) + " us is longer than the frame (" +
                             std::to_string(m.frame_duration_us) + " us at " + table +
                             ".frame_rate_hz = " + rate_text(m.frame_duration_us) + ")");
    if (m.exposure_us && *m.exposure_us == 0) return key_error(file, table + ".exposure_us", "must be > 0");
    if (m.roi) {
        const auto& roi = *m.roi;
        if (roi.x_px < 0 || roi.y_px < 0)
            return key_error(file, table + ".roi", "x_px and y_px must be >= 0");
        const auto right = static_cast<std::int64_t>(roi.x_px) + roi.width_px;
        const auto bottom = static_cast<std::int64_t>(roi.y_px) + roi.height_px;
        if (right > s.width_px)
            return key_error(file, table + ".roi",
                             "x_px + width_px = " + std::to_string(right) + " is outside the sensor (" +
                                 sensor_table + ".width_px = " + std::to_string(s.width_px) + ")");
        if (bottom > s.height_px)
            return key_error(file, table + ".roi",
                             "y_px + height_px = " + std::to_string(bottom) + " is outside the sensor (" +
                                 sensor_table + ".height_px = " + std::to_string(s.height_px) + ")");
    }
    return Status::ok();
}

Status check_at_most(const std::string& file, const std::string& key, double value,
                     const std::string& limit_key, double limit, const char* unit) {
    if (value > limit)
        return key_error(
            file, key,
            format_number(value) + " " + unit + " exceeds " + limit_key + " = " + format_number(limit));
    return Status::ok();
}

}  // namespace

drivers::Status validate_board_config(const BoardConfig& c) {
    const std::string& f = c.file;
    const BoardCameraConfig& cam = c.camera;
    const std::string photo_table = cam.photo_shares_tracking_camera ? "camera" : "camera.photo";

    if (Status s = check_mode(f, "camera.tracking", cam.tracking, "camera", cam.tracking_camera); !s)
        return s;
    if (Status s = check_mode(f, "camera.scan", cam.scan, photo_table, cam.photo_camera); !s) return s;
    if (!cam.photo_shares_tracking_camera && cam.photo_camera.url == cam.tracking_camera.url)
        return key_error(f, "camera.photo.device",
                         "'" + cam.photo_camera.url +
                             "' is the tracking camera too; leave out [camera.photo] to take photos with it");

    // The slit band must lie inside the photo image, or the scan reads nothing.
    const BoardCalibration& cal = c.calibration;
    const double width = cam.photo_camera.width_px;
    const double half = cal.slit_width_px / 2.0;
    if (cal.slit_x_px - half < -0.5 || cal.slit_x_px + half > width - 0.5)
        return key_error(f, "calibration.slit_x_px",
                         format_number(cal.slit_x_px) + " px (band of calibration.slit_width_px = " +
                             format_number(cal.slit_width_px) + ") is outside the photo image (" +
                             photo_table + ".width_px = " + std::to_string(cam.photo_camera.width_px) + ")");
    if (cal.principal_y_px > cam.photo_camera.height_px - 1.0 || cal.principal_y_px < 0)
        return key_error(f, "calibration.principal_y_px",
                         format_number(cal.principal_y_px) + " px is outside the photo image (" +
                             photo_table + ".height_px = " + std::to_string(cam.photo_camera.height_px) +
                             ")");

    // Limits: the ranges again (a JSON config did not pass the TOML reader).
    for (auto channel : protocol::modbus::kAllLightChannels) {
        const auto v = c.limits.max_intensity_permille[protocol::modbus::index_of(channel)];
        if (v > 1000)
            return key_error(
                f, std::string("limits.max_intensity_permille.") + protocol::modbus::to_string(channel),
                std::to_string(v) + " is outside 0..1000");
    }
    if (c.limits.max_strobe_duty_permille > 1000)
        return key_error(f, "limits.max_strobe_duty_permille",
                         std::to_string(c.limits.max_strobe_duty_permille) + " is outside 0..1000");
    if (!(c.limits.max_turntable_speed_deg_per_s > 0))
        return key_error(f, "limits.max_turntable_speed_deg_per_s", "must be > 0");
    if (!(c.limits.max_turntable_accel_deg_per_s2 > 0))
        return key_error(f, "limits.max_turntable_accel_deg_per_s2", "must be > 0");
    if (c.limits.estop_reaction_ms == 0) return key_error(f, "limits.estop_reaction_ms", "must be > 0");

    // What the daemon commands must fit inside the limits.
    const std::string speed_key = "limits.max_turntable_speed_deg_per_s";
    const std::string accel_key = "limits.max_turntable_accel_deg_per_s2";
    const double vmax = c.limits.max_turntable_speed_deg_per_s;
    const auto& t = c.can.turntable;
    if (Status s = check_at_most(f, "calibration.scan_speed_deg_per_s", cal.scan_speed_deg_per_s, speed_key,
                                 vmax, "deg/s");
        !s)
        return s;
    if (Status s = check_at_most(f, "calibration.scan_accel_deg_per_s2", cal.scan_accel_deg_per_s2, accel_key,
                                 c.limits.max_turntable_accel_deg_per_s2, "deg/s2");
        !s)
        return s;
    if (Status s = check_at_most(f, "can.profile_velocity_deg_per_s", t.profile_velocity_deg_per_s, speed_key,
                                 vmax, "deg/s");
        !s)
        return s;
    if (Status s = check_at_most(f, "can.homing_speed_deg_per_s", t.homing_speed_deg_per_s, speed_key, vmax,
                                 "deg/s");
        !s)
        return s;
    if (Status s = check_at_most(f, "can.homing_zero_speed_deg_per_s", t.homing_zero_speed_deg_per_s,
                                 speed_key, vmax, "deg/s");
        !s)
        return s;
    if (!(cal.scan_speed_deg_per_s > 0))
        return key_error(f, "calibration.scan_speed_deg_per_s", "must be > 0");
    if (!(cal.scan_accel_deg_per_s2 > 0))
        return key_error(f, "calibration.scan_accel_deg_per_s2", "must be > 0");
    if (cal.panorama_columns == 0) return key_error(f, "calibration.panorama_columns", "must be > 0");
    if (!(cal.px_per_mm > 0)) return key_error(f, "calibration.px_per_mm", "must be > 0");

    // CAN: name the board-file keys before the driver's own check runs.
    if (t.master_node_id == t.node_id)
        return key_error(
            f, "can.master_node",
            std::to_string(t.master_node_id) + " equals can.drive_node (the nodes need distinct ids)");
    if (t.counts_per_turn == 0) return key_error(f, "can.counts_per_turn", "must be > 0");
    if (t.heartbeat_timeout_ms <= t.drive_heartbeat_ms)
        return key_error(
            f, "can.heartbeat_timeout_ms",
            std::to_string(t.heartbeat_timeout_ms) +
                " ms must exceed can.drive_heartbeat_ms = " + std::to_string(t.drive_heartbeat_ms) + " ms");
    if (t.pdo_timeout_us != 0 && t.pdo_timeout_us <= t.sync_period_us)
        return key_error(f, "can.pdo_timeout_us",
                         std::to_string(t.pdo_timeout_us) + " us must exceed can.sync_period_us = " +
                             std::to_string(t.sync_period_us) + " us (0: five SYNC periods)");
    if (t.master_timeout_ms != 0 && t.master_timeout_ms <= t.master_heartbeat_ms)
        return key_error(f, "can.master_timeout_ms",
                         std::to_string(t.master_timeout_ms) +
                             " ms must be 0 or exceed can.master_heartbeat_ms = " +
                             std::to_string(t.master_heartbeat_ms) + " ms");
    if (Status s = drivers::validate(t, "can"); !s) return s.prefix(f);

    // Modbus: the controller's watchdog is what switches the lights off when
    // emaskd dies, so it is always on and fed more often than it expires.
    const auto& light = c.modbus.light;
    if (light.watchdog_timeout_ms < 10) return key_error(f, "modbus.watchdog_ms", "must be 10..60000");
    if (light.watchdog_feed_period_ms >= light.watchdog_timeout_ms)
        return key_error(f, "modbus.watchdog_feed_ms",
                         std::to_string(light.watchdog_feed_period_ms) +
                             " ms must be shorter than modbus.watchdog_ms = " +
                             std::to_string(light.watchdog_timeout_ms) + " ms");

    if (Status s = drivers::validate_gpio_config(c.gpio.lines, "gpio.lines"); !s) return s.prefix(f);
    if (c.storage.max_bytes == 0) return key_error(f, "storage.max_mb", "must be > 0");
    if (c.storage.path.empty()) return key_error(f, "storage.path", "must not be empty");
    return Status::ok();
}

}  // namespace emask::firmware
