// emask-sim's own configuration: where each virtual device listens, read
// from the same board file the firmware reads (boards/sim/board.toml), then
// overridden by command-line flags.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "emask/drivers/status.hpp"

namespace emask::sim::app {

struct SimConfig {
    std::string board_file;   // as given (for messages)
    std::string can_path;     // simcan socket
    std::string gpio_path;    // simgpio socket
    std::string camera_path;  // simcam socket
    std::string hid_path;     // hidsock socket
    // Devices the kernel provides instead (boards/sim-kernel): the URL, and
    // the simulator path above is then empty.
    std::string can_kernel_url;     // socketcan:IFACE: the virtual drive joins that bus
    std::string camera_kernel_url;  // v4l2:PATH: the kernel's camera (vivid); no simulated camera
    std::string hid_kernel_url;     // hidg:PATH: the USB gadget; no simulated HID link
    std::string ctl_path;           // control socket
    std::string modbus_tcp_host = "127.0.0.1";
    std::uint16_t modbus_tcp_port = 0;  // 0: pick a free port
    std::string modbus_rtu_link;        // symlink to the pty slave the firmware opens
    std::string rtu_path_file;          // the pty slave's path is written here
    std::uint32_t modbus_baud = 115200;
    std::uint8_t modbus_slave_id = 1;
    std::uint8_t drive_node = 1;
    std::uint32_t counts_per_turn = 1U << 20;
    std::string endpoints_json;  // empty: not written
    std::string truth_dir;       // empty: no truth files
    std::string can_log;         // empty: no candump log
    std::string subject_dir;     // empty: the procedural subject
    std::string performance = "dao";
    std::string scene = "auto";
    std::string hid_speed = "high";
    // The camera pose from [calibration].
    double slit_x_px = 727.5;
    double principal_y_px = 543.5;
    double px_per_mm = 3.4;
    double camera_distance_mm = 1000.0;
    std::uint32_t sensor_width_px = 1456;
    std::uint32_t sensor_height_px = 1088;
};

// Expands ${NAME} and ${NAME:-default} from the environment. Errors
// (kInvalidArgument, naming `what`): an unterminated ${, an empty name, or
// ${NAME} with NAME unset and no default.
drivers::Expected<std::string> expand_env(std::string_view text, std::string_view what);

// Reads `board_file`. Device URLs must use the simulator schemes (simcan:,
// simgpio:, simcam:, hidsock:, rtu: for Modbus) — another scheme means the
// file is not a simulated board — except that can.bus may be socketcan:,
// camera.device v4l2: and usb.hid hidg: (the kernel-in-the-loop board). Errors (kInvalidArgument /
// kNotFound), each naming the file and the key: unreadable file, TOML syntax (with line and column), a
// missing or mistyped key, a wrong scheme, a value out of range.
drivers::Expected<SimConfig> load_sim_config(const std::string& board_file);

// "HOST:PORT" (HOST must be a loopback address). Errors name `what`.
drivers::Status parse_tcp_endpoint(std::string_view text, std::string_view what, std::string& host,
                                   std::uint16_t& port);

}  // namespace emask::sim::app
