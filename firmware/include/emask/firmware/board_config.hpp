// The board configuration: everything emaskd needs to know about one
// appliance, read from boards/<board>/board.toml (docs/firmware-config.md).
//
// Every value is typed and carries its unit; the driver-facing parts are
// produced directly in the drivers' own config types (GpioConfig,
// TurntableConfig, ModbusLinkConfig, ...) and checked with the drivers' own
// validators, so the daemon hands them on unchanged.
//
// Errors are one line each, `FILE: KEY: what is wrong` (TOML syntax errors:
// `FILE:LINE:COLUMN: ...`), so that `emaskd --check` can print them as they
// are and refuse to start. Unknown keys are errors too: a typo must not fall
// back to a default silently.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "emask/drivers/camera.hpp"
#include "emask/drivers/device_url.hpp"
#include "emask/drivers/gpio.hpp"
#include "emask/drivers/light_controller.hpp"
#include "emask/drivers/modbus_link.hpp"
#include "emask/drivers/status.hpp"
#include "emask/drivers/turntable_config.hpp"
#include "emask/protocol/hid/report.hpp"
#include "emask/protocol/modbus/light_channel.hpp"

namespace emask::firmware {

// ---- camera ---------------------------------------------------------------

// One physical camera.
struct CameraSensorConfig {
    std::string url;              // expanded; a relative socket/device path resolved against the board folder
    drivers::DeviceUrl device;    // `url` parsed (scheme one of drivers::camera_schemes())
    std::uint32_t width_px = 0;   // the size the daemon configures, 16..16384
    std::uint32_t height_px = 0;  // 16..16384
    drivers::PixelFormat format = drivers::PixelFormat::kMono8;
    std::uint32_t readout_us = 0;    // sensor readout, for mid-exposure stamps; 0 = unknown
    std::uint32_t buffer_count = 4;  // driver buffers, 2..16
};

// How a camera is run in one activity (tracking, slit scan).
struct CameraModeConfig {
    std::uint32_t frame_duration_us = 16'667;  // 1 / frame rate
    std::optional<std::uint32_t> exposure_us;  // manual exposure (<= frame_duration_us); none: auto
    std::optional<double> analogue_gain;       // multiplier, 1..64; none: device default
    std::optional<drivers::RectPx> roi;        // sensor crop (inside the sensor size); none: full
};

struct BoardCameraConfig {
    CameraSensorConfig tracking_camera;  // [camera]: tracks the dots
    CameraModeConfig tracking;           // [camera.tracking]
    // True when the board has no [camera.photo]: the slit-scan photo is
    // taken by the tracking camera (photo_camera is then a copy of it).
    bool photo_shares_tracking_camera = true;
    CameraSensorConfig photo_camera;  // [camera.photo]: takes the slit-scan photo
    CameraModeConfig scan;            // [camera.scan]: the photo camera during a scan
};

// ---- devices --------------------------------------------------------------

struct BoardGpioConfig {
    std::string chip_url;       // gpiod:CHIP or simgpio:PATH
    drivers::DeviceUrl chip;    // parsed
    drivers::GpioConfig lines;  // roles -> lines, consumer; passes drivers::validate_gpio_config
};

struct BoardModbusConfig {
    // The complete link URL (rtu:DEVICE:BAUD:FORMAT:SLAVE[:rs485] or
    // tcp:IPV4:PORT:UNIT): a short rtu:DEVICE:BAUD / tcp:IPV4:PORT in the
    // file is completed with modbus.format and modbus.slave_id.
    std::string url;
    drivers::ModbusLinkConfig link;         // `url` parsed by drivers::parse_modbus_url
    drivers::ModbusLinkOptions options;     // connect timeout
    drivers::LightControllerOptions light;  // request timeout, attempts, watchdog
};

struct BoardCanConfig {
    std::string url;         // socketcan:IFACE or simcan:PATH
    drivers::DeviceUrl bus;  // parsed
    drivers::TurntableConfig
        turntable;  // nodes, geometry, cycle, homing, motion limits; passes drivers::validate
};

enum class HidTransport : std::uint8_t { kHidg, kHidSock };

struct BoardUsbConfig {
    std::string url;  // hidg:/dev/hidgN[:SIZE] or hidsock:PATH[:SIZE] (device side)
    HidTransport transport = HidTransport::kHidg;
    std::string path;  // the gadget device or the simulator's socket
    protocol::hid::ReportSize report_size = protocol::hid::ReportSize::kHighSpeed;
};

// How the daemon runs on its board ([daemon]).
struct BoardDaemonConfig {
    // SCHED_FIFO priority of the whole daemon (every thread inherits it),
    // 1..99; 0 = the normal time-sharing scheduler. A loaded board keeps the
    // frame path's latency bounded with it (docs/firmware-config.md); it
    // needs RLIMIT_RTPRIO (LimitRTPRIO= in emaskd.service) or CAP_SYS_NICE.
    std::uint8_t realtime_priority = 0;
};

struct BoardStorageConfig {
    std::string path;                             // session folder; relative: to the board folder
    std::uint64_t max_bytes = 0;                  // all sessions together (storage.max_mb)
    std::uint32_t max_sessions = 1000;            // oldest beyond this may be pruned
    std::uint64_t min_free_bytes = 256ULL << 20;  // refuse to record below this free space
};

// What the safety supervisor enforces, whatever the host asks for.
struct BoardLimits {
    // Per light channel, indexed by protocol::modbus::index_of(LightChannel), 0..1000.
    std::array<std::uint16_t, protocol::modbus::kLightChannelCount> max_intensity_permille{1000, 1000, 1000};
    std::uint16_t max_strobe_duty_permille = 250;  // strobe on-time / period, 0..1000
    double max_turntable_speed_deg_per_s = 60.0;
    double max_turntable_accel_deg_per_s2 = 30.0;
    std::uint32_t estop_reaction_ms = 20;  // target: e-stop edge -> lights off and quick stop sent
};

struct BoardCalibration {
    double slit_x_px = 0;                   // photo image column where the turntable axis projects
    double slit_width_px = 1;               // columns of the band around slit_x_px taken per frame
    double principal_y_px = 0;              // photo image row of the optical centre
    double px_per_mm = 0;                   // photo image scale at the axis
    double camera_distance_mm = 0;          // optical centre to the turntable axis
    double camera_height_mm = 0;            // optical centre above the reference height (the head's centre)
    double camera_tilt_deg = 0;             // pitch, positive looking down
    std::uint32_t panorama_columns = 2048;  // slit-scan columns per turn
    double scan_margin_deg = 10;            // scanned past 360 deg (seam overlap)
    double scan_speed_deg_per_s = 36;       // one turn in 10 s
    double scan_accel_deg_per_s2 = 18;      // ramp to and from scan speed (2 s at the defaults)
};

// The table turns this far while ramping up to (or down from) scan speed.
double scan_ramp_deg(const BoardCalibration& calibration) noexcept;

struct BoardConfig {
    std::string file;         // the board file as given (messages)
    std::string name;         // [board].name, e.g. "rpi5-gs"
    std::string description;  // [board].description
    BoardCameraConfig camera;
    BoardGpioConfig gpio;
    BoardModbusConfig modbus;
    BoardCanConfig can;
    BoardUsbConfig usb;
    BoardStorageConfig storage;
    BoardDaemonConfig daemon;
    BoardLimits limits;
    BoardCalibration calibration;
    bool simulated = false;  // the file has a [sim] table (read by emask-sim only)
};

// Expands ${NAME} and ${NAME:-default} from the environment (an empty
// variable counts as unset). Errors (kInvalidArgument, prefixed with `what`):
// an unterminated ${, an empty name, ${NAME} with NAME unset and no default.
drivers::Expected<std::string> expand_env(std::string_view text, std::string_view what);

// Reads and checks a board file. Relative paths in it are relative to its
// folder; every string is env-expanded first. Errors, one line each, naming
// `path` and the key: kNotFound (no such file), kInvalidArgument for TOML
// syntax (with line:column), an unknown key (with a suggestion), a missing
// required key, a wrong type, a value out of range (naming the range), an
// inconsistency (exposure longer than the frame, slit outside the image, equal
// node ids, ...) and whatever the drivers' own parsers and validators refuse.
drivers::Expected<BoardConfig> load_board_config(const std::string& path);

// As load_board_config, from text: `file` names it in messages and its folder
// is the base for relative paths.
drivers::Expected<BoardConfig> parse_board_config(std::string_view toml_text, const std::string& file);

// The consistency checks load_board_config runs after reading (also run on a
// config read back from JSON). Errors: kInvalidArgument `FILE: KEY: ...`.
drivers::Status validate_board_config(const BoardConfig& config);

// The driver camera configs for tracking and for the slit scan.
drivers::CameraConfig tracking_camera_config(const BoardConfig& config);
drivers::CameraConfig scan_camera_config(const BoardConfig& config);

// A human summary, one item per line, for `emaskd --check`.
std::string describe(const BoardConfig& config);

}  // namespace emask::firmware
