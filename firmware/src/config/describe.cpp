// The human summary `emaskd --check` prints: one device or topic per line,
// with the resolved URLs, so a technician sees what the daemon will open.
#include <cstdio>
#include <sstream>

#include "emask/firmware/board_config.hpp"
#include "toml_reader.hpp"

namespace emask::firmware {
namespace {

using detail::format_number;

std::string fixed(double v, int decimals) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    return buf;
}

std::string sensor_text(const CameraSensorConfig& s) {
    return s.url + "  " + std::to_string(s.width_px) + "x" + std::to_string(s.height_px) + " " +
           drivers::to_string(s.format) + ", readout " + std::to_string(s.readout_us) + " us";
}

std::string mode_text(const CameraModeConfig& m) {
    std::string t = fixed(1e6 / m.frame_duration_us, 2) + " fps (" + std::to_string(m.frame_duration_us) +
                    " us), exposure " + (m.exposure_us ? std::to_string(*m.exposure_us) + " us" : "auto");
    if (m.analogue_gain) t += ", gain " + format_number(*m.analogue_gain);
    if (m.roi)
        t += ", roi " + std::to_string(m.roi->width_px) + "x" + std::to_string(m.roi->height_px) + "+" +
             std::to_string(m.roi->x_px) + "+" + std::to_string(m.roi->y_px);
    return t;
}

std::string line_text(const drivers::GpioLineConfig& l) {
    std::string t = l.line.text();
    if (l.active_low) t += " active-low";
    if (l.bias != drivers::GpioBias::kAsIs) t += std::string(" ") + drivers::to_string(l.bias);
    if (l.debounce_us != 0) t += " debounce " + std::to_string(l.debounce_us) + " us";
    return t;
}

}  // namespace

std::string describe(const BoardConfig& c) {
    std::ostringstream o;
    o << "board " << c.name << (c.simulated ? " (simulated)" : "") << ": " << c.description << "\n";
    o << "  file             " << c.file << "\n";
    o << "  tracking camera  " << sensor_text(c.camera.tracking_camera) << "\n";
    o << "    tracking       " << mode_text(c.camera.tracking) << "\n";
    o << "  photo camera     "
      << (c.camera.photo_shares_tracking_camera ? "the tracking camera" : sensor_text(c.camera.photo_camera))
      << "\n";
    o << "    scan           " << mode_text(c.camera.scan) << "\n";
    o << "  gpio             " << c.gpio.chip_url << " (consumer " << c.gpio.lines.consumer << ")\n";
    for (drivers::GpioRole role : drivers::kAllGpioRoles) {
        if (const auto* l = c.gpio.lines.find(role)) {
            const std::string name = drivers::to_string(role);
            o << "    " << name << std::string(name.size() < 17 ? 17 - name.size() : 1, ' ') << line_text(*l)
              << "\n";
        }
    }
    const auto& light = c.modbus.light;
    o << "  light (modbus)   " << c.modbus.url << ", " << light.timeout_ms << " ms x " << light.attempts
      << " attempts, watchdog " << light.watchdog_timeout_ms << " ms\n";
    const auto& t = c.can.turntable;
    o << "  turntable (can)  " << c.can.url << ", drive node " << int(t.node_id) << ", master node "
      << int(t.master_node_id) << ", " << t.counts_per_turn << " counts/turn, SYNC " << t.sync_period_us
      << " us, homing method " << int(t.homing_method) << "\n";
    o << "  usb hid          " << c.usb.url << " (" << protocol::hid::report_bytes(c.usb.report_size)
      << "-byte reports)\n";
    o << "  storage          " << c.storage.path << ", at most " << (c.storage.max_bytes >> 20) << " MB and "
      << c.storage.max_sessions << " sessions, keeps " << (c.storage.min_free_bytes >> 20) << " MB free\n";
    o << "  daemon           "
      << (c.daemon.realtime_priority > 0 ? "SCHED_FIFO priority " + std::to_string(c.daemon.realtime_priority)
                                         : std::string("normal scheduling (no realtime priority)"))
      << "\n";
    const auto& l = c.limits;
    o << "  limits           intensity coax/photo/line " << l.max_intensity_permille[0] << "/"
      << l.max_intensity_permille[1] << "/" << l.max_intensity_permille[2] << " permille, strobe duty "
      << l.max_strobe_duty_permille << " permille, turntable "
      << format_number(l.max_turntable_speed_deg_per_s) << " deg/s and "
      << format_number(l.max_turntable_accel_deg_per_s2) << " deg/s2, e-stop reaction " << l.estop_reaction_ms
      << " ms\n";
    const auto& cal = c.calibration;
    o << "  calibration      slit x " << format_number(cal.slit_x_px) << " px (band "
      << format_number(cal.slit_width_px) << " px), principal y " << format_number(cal.principal_y_px)
      << " px, " << format_number(cal.px_per_mm) << " px/mm, camera " << format_number(cal.camera_distance_mm)
      << " mm from the axis, height " << format_number(cal.camera_height_mm) << " mm, tilt "
      << format_number(cal.camera_tilt_deg) << " deg\n";
    const double turn_s = 360.0 / cal.scan_speed_deg_per_s;
    const double columns_per_frame =
        cal.panorama_columns * cal.scan_speed_deg_per_s / 360.0 * c.camera.scan.frame_duration_us / 1e6;
    o << "  scan             " << cal.panorama_columns << " columns/turn at "
      << format_number(cal.scan_speed_deg_per_s) << " deg/s (" << fixed(turn_s, 1) << " s a turn) + "
      << format_number(cal.scan_margin_deg) << " deg margin, ramp "
      << format_number(cal.scan_accel_deg_per_s2) << " deg/s2 (" << fixed(scan_ramp_deg(cal), 1) << " deg), "
      << fixed(columns_per_frame, 2) << " panorama columns per scan frame\n";
    return o.str();
}

}  // namespace emask::firmware
