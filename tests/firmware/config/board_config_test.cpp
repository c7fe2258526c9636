// emask_firmware_config: the shipped boards load, every error class names the
// file and the key, env expansion, relative paths, the driver configs it
// produces, describe() and the JSON round trip.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "emask/firmware/board_config.hpp"
#include "emask/firmware/config/board_config_json.hpp"

namespace emask::firmware {
namespace {

namespace fs = std::filesystem;
using drivers::GpioBias;
using drivers::GpioRole;
using drivers::StatusCode;

const std::string kSource = EMASK_SOURCE_DIR;

class TempDir {
public:
    TempDir() {
        std::string tmpl = (fs::temp_directory_path() / "emask-config-test-XXXXXX").string();
        if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
        path_ = tmpl;
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path_, ec);
    }
    const fs::path& path() const { return path_; }
    std::string write(const std::string& name, const std::string& text) const {
        const fs::path p = path_ / name;
        fs::create_directories(p.parent_path());
        std::ofstream(p) << text;
        return p.string();
    }

private:
    fs::path path_;
};

// Sets an environment variable for one test.
class ScopedEnv {
public:
    ScopedEnv(const char* name, const char* value) : name_(name) {
        if (const char* old = std::getenv(name)) old_ = old;
        if (value != nullptr)
            ::setenv(name, value, 1);
        else
            ::unsetenv(name);
    }
    ~ScopedEnv() {
        if (old_)
            ::setenv(name_.c_str(), old_->c_str(), 1);
        else
            ::unsetenv(name_.c_str());
    }

private:
    std::string name_;
    std::optional<std::string> old_;
};

// A valid real-hardware board, one key per line so tests can edit it.
const char* const kBase = R"([board]
name = "test"
description = "unit test board"

[camera]
device = "v4l2:/dev/video7"
width_px = 640
height_px = 480
format = "yuyv"

[camera.tracking]
frame_rate_hz = 50.0
exposure_us = 2000

[camera.scan]
frame_rate_hz = 25.0
exposure_us = 30000

[gpio]
chip = "gpiod:gpiochip0"

[gpio.lines]
light_enable = "GPIO17"
strobe = 18
estop = { line = "GPIO5", bias = "pull-up", debounce_us = 1000 }
start_button = { line = "6", active_low = true, bias = "pull-down" }

[modbus]
link = "rtu:/dev/ttyUSB3:57600:8E1:7"

[can]
bus = "socketcan:can1"
drive_node = 5
master_node = 100
counts_per_turn = 36000
sync_period_us = 5000

[usb]
hid = "hidg:/dev/hidg1:64"

[storage]
path = "/srv/sessions"
max_mb = 100

[limits]
max_intensity_permille = { coax = 700, photo = 900, line = 500 }
max_strobe_duty_permille = 300
max_turntable_speed_deg_per_s = 45.0
max_turntable_accel_deg_per_s2 = 20.0

[calibration]
slit_x_px = 320
px_per_mm = 1.5
camera_distance_mm = 800
)";

// kBase with the first occurrence of `from` replaced by `to` (which must exist).
std::string edit(const std::string& from, const std::string& to, std::string text = kBase) {
    const auto at = text.find(from);
    if (at == std::string::npos) throw std::logic_error("edit: '" + from + "' not in the base board");
    text.replace(at, from.size(), to);
    return text;
}

// Loads `text` as a board file; returns the error message ("" when it loads).
struct Loaded {
    std::string file;
    drivers::Expected<BoardConfig> result;
};
Loaded load_text(const TempDir& dir, const std::string& text, const std::string& name = "board.toml") {
    const std::string file = dir.write(name, text);
    return {file, load_board_config(file)};
}

std::string error_of(const Loaded& l) { return l.result ? std::string() : l.result.status().message(); }

// ---- shipped boards --------------------------------------------------------

TEST(BoardConfigShipped, SimLoads) {
    ScopedEnv env("EMASK_SIM_DIR", nullptr);
    auto c = load_board_config(kSource + "/boards/sim/board.toml");
    ASSERT_TRUE(c) << c.status().message();
    EXPECT_EQ(c->name, "sim");
    EXPECT_TRUE(c->simulated);
    EXPECT_EQ(c->camera.tracking_camera.url, "simcam:/tmp/emask-sim/camera.sock");
    EXPECT_TRUE(c->camera.photo_shares_tracking_camera);
    EXPECT_EQ(c->camera.photo_camera.url, c->camera.tracking_camera.url);
    EXPECT_EQ(c->gpio.chip.scheme, "simgpio");
    EXPECT_EQ(c->modbus.url, "rtu:/tmp/emask-sim/modbus-tty:115200:8N1:1");
    EXPECT_EQ(c->modbus.link.device, "/tmp/emask-sim/modbus-tty");
    EXPECT_EQ(c->usb.transport, HidTransport::kHidSock);
    EXPECT_EQ(c->usb.path, "/tmp/emask-sim/hid.sock");
    EXPECT_EQ(c->storage.path, "/tmp/emask-sim/sessions");
    EXPECT_EQ(c->storage.max_bytes, 2048ULL << 20);
    EXPECT_EQ(c->can.turntable.homing_method, 19);
}

TEST(BoardConfigShipped, Rpi5GlobalShutterLoads) {
    auto c = load_board_config(kSource + "/boards/rpi5-gs/board.toml");
    ASSERT_TRUE(c) << c.status().message();
    EXPECT_EQ(c->name, "rpi5-gs");
    EXPECT_FALSE(c->simulated);
    EXPECT_EQ(c->camera.tracking_camera.device.scheme, "libcamera");
    EXPECT_NE(c->camera.tracking_camera.url.find("imx296"), std::string::npos);
    EXPECT_FALSE(c->camera.photo_shares_tracking_camera);
    EXPECT_NE(c->camera.photo_camera.url.find("imx477"), std::string::npos);
    EXPECT_EQ(c->camera.photo_camera.width_px, 2028U);
    EXPECT_EQ(c->camera.scan.frame_duration_us, 25'000U);
    EXPECT_EQ(c->gpio.chip_url, "gpiod:pinctrl-rp1");
    const auto* estop = c->gpio.lines.find(GpioRole::kEstop);
    ASSERT_NE(estop, nullptr);
    EXPECT_EQ(estop->line.name, "GPIO5");
    EXPECT_EQ(estop->bias, GpioBias::kPullUp);
    EXPECT_EQ(c->modbus.link.transport, drivers::ModbusTransport::kRtu);
    EXPECT_EQ(c->modbus.link.device, "/dev/ttyUSB0");
    EXPECT_EQ(c->modbus.link.baud, 115200);
    EXPECT_EQ(c->can.url, "socketcan:can0");
    EXPECT_EQ(c->usb.transport, HidTransport::kHidg);
    EXPECT_EQ(c->usb.path, "/dev/hidg0");
    EXPECT_EQ(c->usb.report_size, protocol::hid::ReportSize::kHighSpeed);
    EXPECT_EQ(c->storage.path, "/var/lib/emask/sessions");
    EXPECT_EQ(
        c->limits.max_intensity_permille[protocol::modbus::index_of(protocol::modbus::LightChannel::kLine)],
        600);
}

TEST(BoardConfigShipped, Rpi4UvcLoads) {
    auto c = load_board_config(kSource + "/boards/rpi4-uvc/board.toml");
    ASSERT_TRUE(c) << c.status().message();
    EXPECT_EQ(c->name, "rpi4-uvc");
    EXPECT_EQ(c->camera.tracking_camera.url, "v4l2:/dev/video0");
    EXPECT_EQ(c->camera.tracking_camera.format, drivers::PixelFormat::kYuyv);
    EXPECT_TRUE(c->camera.photo_shares_tracking_camera);
    EXPECT_EQ(c->gpio.chip_url, "gpiod:gpiochip0");
    EXPECT_EQ(c->camera.tracking.frame_duration_us, 33'333U);
}

TEST(BoardConfigShipped, SimFastLoads) {
    auto c = load_board_config(kSource + "/boards/sim-fast/board.toml");
    ASSERT_TRUE(c) << c.status().message();
    EXPECT_EQ(c->name, "sim-fast");
    EXPECT_EQ(c->camera.tracking.frame_duration_us, 8'333U);  // 120 Hz
    // The tracking image is the 768 x 512 crop at the sensor's centre (512
    // rows read out in 7578 us: the sim's camera test checks the rate).
    const drivers::CameraConfig t = tracking_camera_config(*c);
    EXPECT_EQ(t.roi, (drivers::RectPx{344, 288, 768, 512}));
    EXPECT_EQ(t.width_px, 768U);
    EXPECT_EQ(t.height_px, 512U);
    // The photo keeps the whole sensor.
    const drivers::CameraConfig s = scan_camera_config(*c);
    EXPECT_FALSE(s.roi.has_value());
    EXPECT_EQ(s.width_px, 1456U);
    EXPECT_EQ(s.height_px, 1088U);
}

// ---- driver configs ----------------------------------------------------------

TEST(BoardConfigDrivers, GpioConfigProduced) {
    TempDir dir;
    auto l = load_text(dir, kBase);
    ASSERT_TRUE(l.result) << error_of(l);
    const drivers::GpioConfig& g = l.result->gpio.lines;
    EXPECT_EQ(g.consumer, "emaskd");
    ASSERT_NE(g.find(GpioRole::kLightEnable), nullptr);
    EXPECT_EQ(g.find(GpioRole::kLightEnable)->line.name, "GPIO17");
    ASSERT_NE(g.find(GpioRole::kStrobe), nullptr);
    EXPECT_EQ(g.find(GpioRole::kStrobe)->line.offset, std::optional<std::uint32_t>(18));
    EXPECT_TRUE(g.find(GpioRole::kStrobe)->line.name.empty());
    const auto* estop = g.find(GpioRole::kEstop);
    ASSERT_NE(estop, nullptr);
    EXPECT_FALSE(estop->active_low);
    EXPECT_EQ(estop->bias, GpioBias::kPullUp);
    EXPECT_EQ(estop->debounce_us, 1000U);
    const auto* start = g.find(GpioRole::kStartButton);
    ASSERT_NE(start, nullptr);
    EXPECT_EQ(start->line.offset, std::optional<std::uint32_t>(6));  // "6" is an offset
    EXPECT_TRUE(start->active_low);
    EXPECT_EQ(start->bias, GpioBias::kPullDown);
    EXPECT_EQ(g.find(GpioRole::kProjectorEnable), nullptr);
    EXPECT_EQ(g.find(GpioRole::kStatusLed), nullptr);
    EXPECT_TRUE(drivers::validate_gpio_config(g, "gpio"));
}

TEST(BoardConfigDrivers, TurntableConfigProduced) {
    TempDir dir;
    auto l = load_text(dir, kBase);
    ASSERT_TRUE(l.result) << error_of(l);
    const drivers::TurntableConfig& t = l.result->can.turntable;
    EXPECT_EQ(t.node_id, 5);
    EXPECT_EQ(t.master_node_id, 100);
    EXPECT_EQ(t.counts_per_turn, 36000U);
    EXPECT_EQ(t.sync_period_us, 5000U);
    EXPECT_DOUBLE_EQ(t.max_velocity_deg_per_s, 45.0);   // from [limits]
    EXPECT_DOUBLE_EQ(t.acceleration_deg_per_s2, 20.0);  // from [limits]
    EXPECT_DOUBLE_EQ(t.profile_velocity_deg_per_s, 30.0);
    EXPECT_EQ(t.homing_method, 37);  // the driver's default when not given
    EXPECT_TRUE(drivers::validate(t));
    EXPECT_EQ(l.result->can.bus.scheme, "socketcan");
    EXPECT_EQ(l.result->can.bus.field(0), "can1");
}

TEST(BoardConfigDrivers, ModbusUrlParsedAndCompleted) {
    TempDir dir;
    auto full = load_text(dir, kBase);
    ASSERT_TRUE(full.result) << error_of(full);
    const auto& link = full.result->modbus.link;
    EXPECT_EQ(link.device, "/dev/ttyUSB3");
    EXPECT_EQ(link.baud, 57600);
    EXPECT_EQ(link.parity, 'E');
    EXPECT_EQ(link.slave_id, 7);

    auto short_rtu =
        load_text(dir, edit("link = \"rtu:/dev/ttyUSB3:57600:8E1:7\"",
                            "link = \"rtu:/dev/ttyUSB3:57600\"\nslave_id = 3\nformat = \"8O2\""));
    ASSERT_TRUE(short_rtu.result) << error_of(short_rtu);
    EXPECT_EQ(short_rtu.result->modbus.url, "rtu:/dev/ttyUSB3:57600:8O2:3");
    EXPECT_EQ(short_rtu.result->modbus.link.slave_id, 3);
    EXPECT_EQ(short_rtu.result->modbus.link.stop_bits, 2);

    auto tcp =
        load_text(dir, edit("link = \"rtu:/dev/ttyUSB3:57600:8E1:7\"", "link = \"tcp:192.0.2.4:502\""));
    ASSERT_TRUE(tcp.result) << error_of(tcp);
    EXPECT_EQ(tcp.result->modbus.url, "tcp:192.0.2.4:502:1");
    EXPECT_EQ(tcp.result->modbus.link.port, 502);
}

TEST(BoardConfigDrivers, CameraConfigs) {
    TempDir dir;
    auto l = load_text(dir, edit("exposure_us = 2000",
                                 "exposure_us = 2000\nanalogue_gain = 2.5\nroi = { x_px = 8, "
                                 "y_px = 4, width_px = 320, height_px = 240 }"));
    ASSERT_TRUE(l.result) << error_of(l);
    const drivers::CameraConfig t = tracking_camera_config(*l.result);
    EXPECT_EQ(t.width_px, 320U);  // a ROI is read out unscaled: the image is the crop
    EXPECT_EQ(t.height_px, 240U);
    EXPECT_EQ(t.format, drivers::PixelFormat::kYuyv);
    EXPECT_EQ(t.frame_duration_us, 20'000U);
    EXPECT_EQ(t.exposure_us, std::optional<std::uint32_t>(2000));
    ASSERT_TRUE(t.analogue_gain.has_value());
    EXPECT_FLOAT_EQ(*t.analogue_gain, 2.5F);
    EXPECT_EQ(t.roi, (drivers::RectPx{8, 4, 320, 240}));
    const drivers::CameraConfig s = scan_camera_config(*l.result);
    EXPECT_EQ(s.width_px, 640U);  // no ROI: the sensor size
    EXPECT_EQ(s.frame_duration_us, 40'000U);
    EXPECT_EQ(s.exposure_us, std::optional<std::uint32_t>(30000));
    EXPECT_FALSE(s.roi.has_value());
    EXPECT_FALSE(s.analogue_gain.has_value());
}

TEST(BoardConfigDrivers, SeparatePhotoCamera) {
    TempDir dir;
    auto l = load_text(dir, edit("[camera.scan]",
                                 "[camera.photo]\ndevice = \"libcamera:1\"\nwidth_px = 2028\n"
                                 "height_px = 1520\nformat = \"rgb888\"\n\n[camera.scan]"));
    ASSERT_TRUE(l.result) << error_of(l);
    EXPECT_FALSE(l.result->camera.photo_shares_tracking_camera);
    EXPECT_EQ(l.result->camera.photo_camera.device.scheme, "libcamera");
    const drivers::CameraConfig s = scan_camera_config(*l.result);
    EXPECT_EQ(s.width_px, 2028U);
    EXPECT_EQ(s.format, drivers::PixelFormat::kRgb888);
    EXPECT_EQ(tracking_camera_config(*l.result).width_px, 640U);
    // principal_y_px defaults to the photo image's centre row.
    EXPECT_DOUBLE_EQ(l.result->calibration.principal_y_px, 759.5);
}

TEST(BoardConfigDrivers, Defaults) {
    TempDir dir;
    auto l = load_text(dir, kBase);
    ASSERT_TRUE(l.result) << error_of(l);
    const BoardConfig& c = *l.result;
    EXPECT_EQ(c.calibration.panorama_columns, 2048U);
    EXPECT_DOUBLE_EQ(c.calibration.scan_speed_deg_per_s, 36.0);
    EXPECT_DOUBLE_EQ(c.calibration.principal_y_px, 239.5);
    EXPECT_DOUBLE_EQ(scan_ramp_deg(c.calibration), 36.0);  // 36^2 / (2 * 18)
    EXPECT_EQ(c.modbus.light.watchdog_timeout_ms, 1000U);
    EXPECT_EQ(c.limits.estop_reaction_ms, 20U);
    EXPECT_EQ(c.storage.max_sessions, 1000U);
    EXPECT_EQ(c.usb.report_size, protocol::hid::ReportSize::kFullSpeed);
}

// ---- env expansion and relative paths ------------------------------------------

TEST(BoardConfigEnv, ExpandEnv) {
    ScopedEnv set("EMASK_CFG_TEST_SET", "/run/x");
    ScopedEnv empty("EMASK_CFG_TEST_EMPTY", "");
    ScopedEnv unset("EMASK_CFG_TEST_UNSET", nullptr);
    EXPECT_EQ(*expand_env("a${EMASK_CFG_TEST_SET}/b", "k"), "a/run/x/b");
    EXPECT_EQ(*expand_env("${EMASK_CFG_TEST_SET:-/d}", "k"), "/run/x");
    EXPECT_EQ(*expand_env("${EMASK_CFG_TEST_UNSET:-/d}/s", "k"), "/d/s");
    EXPECT_EQ(*expand_env("${EMASK_CFG_TEST_EMPTY:-/d}", "k"), "/d");  // empty counts as unset
    EXPECT_EQ(*expand_env("no $dollar {braces}", "k"), "no $dollar {braces}");
    auto missing = expand_env("${EMASK_CFG_TEST_UNSET}", "F: storage.path");
    ASSERT_FALSE(missing);
    EXPECT_EQ(missing.status().message().rfind(
                  "F: storage.path: environment variable EMASK_CFG_TEST_UNSET is not set", 0),
              0U)
        << missing.status().message();
    auto open = expand_env("${EMASK_CFG_TEST_SET", "k");
    ASSERT_FALSE(open);
    EXPECT_NE(open.status().message().find("unterminated"), std::string::npos);
    auto nameless = expand_env("${:-x}", "k");
    ASSERT_FALSE(nameless);
    EXPECT_NE(nameless.status().message().find("empty variable name"), std::string::npos);
}

TEST(BoardConfigEnv, SimBoardFollowsEmaskSimDir) {
    TempDir dir;
    ScopedEnv env("EMASK_SIM_DIR", dir.path().c_str());
    auto c = load_board_config(kSource + "/boards/sim/board.toml");
    ASSERT_TRUE(c) << c.status().message();
    const std::string d = dir.path().string();
    EXPECT_EQ(c->camera.tracking_camera.url, "simcam:" + d + "/camera.sock");
    EXPECT_EQ(c->gpio.chip_url, "simgpio:" + d + "/gpio.sock");
    EXPECT_EQ(c->can.url, "simcan:" + d + "/can.sock");
    EXPECT_EQ(c->usb.path, d + "/hid.sock");
    EXPECT_EQ(c->modbus.link.device, d + "/modbus-tty");
    EXPECT_EQ(c->storage.path, d + "/sessions");
}

TEST(BoardConfigEnv, UnsetVariableNamesFileAndKey) {
    TempDir dir;
    ScopedEnv unset("EMASK_CFG_TEST_UNSET", nullptr);
    auto l = load_text(dir, edit("path = \"/srv/sessions\"", "path = \"${EMASK_CFG_TEST_UNSET}/s\""));
    EXPECT_EQ(
        error_of(l).rfind(l.file + ": storage.path: environment variable EMASK_CFG_TEST_UNSET is not set", 0),
        0U)
        << error_of(l);
}

TEST(BoardConfigPaths, RelativeToTheBoardFile) {
    TempDir dir;
    std::string text = edit("path = \"/srv/sessions\"", "path = \"data/../sessions\"");
    text = edit("device = \"v4l2:/dev/video7\"", "device = \"simcam:sock/camera.sock\"", text);
    text = edit("chip = \"gpiod:gpiochip0\"", "chip = \"simgpio:gpio.sock\"", text);
    text = edit("bus = \"socketcan:can1\"", "bus = \"simcan:../can.sock\"", text);
    text = edit("hid = \"hidg:/dev/hidg1:64\"", "hid = \"hidsock:hid.sock:1024\"", text);
    text = edit("link = \"rtu:/dev/ttyUSB3:57600:8E1:7\"", "link = \"rtu:tty:115200\"", text);
    auto l = load_text(dir, text, "boards/x/board.toml");
    ASSERT_TRUE(l.result) << error_of(l);
    const std::string board_dir = fs::absolute(dir.path() / "boards/x").string();
    const BoardConfig& c = *l.result;
    EXPECT_EQ(c.storage.path, board_dir + "/sessions");
    EXPECT_EQ(c.camera.tracking_camera.url, "simcam:" + board_dir + "/sock/camera.sock");
    EXPECT_EQ(c.gpio.chip_url, "simgpio:" + board_dir + "/gpio.sock");
    EXPECT_EQ(c.can.url, "simcan:" + fs::absolute(dir.path() / "boards").string() + "/can.sock");
    EXPECT_EQ(c.usb.path, board_dir + "/hid.sock");
    EXPECT_EQ(c.modbus.link.device, board_dir + "/tty");
    EXPECT_EQ(c.modbus.link.baud, 115200);
}

// ---- errors: one line, FILE: KEY: what -------------------------------------------

struct ErrorCase {
    const char* name;
    const char* from;  // edit kBase: replace this ...
    const char* to;    // ... by this
    const char* key;   // the message must start "FILE: KEY: "
    const char* says;  // ... and contain this
};

// gtest prints the case by name, not as bytes.
void PrintTo(const ErrorCase& e, std::ostream* os) { *os << e.name; }

class BoardConfigErrors : public ::testing::TestWithParam<ErrorCase> {};

TEST_P(BoardConfigErrors, NamesFileAndKey) {
    const ErrorCase& e = GetParam();
    TempDir dir;
    auto l = load_text(dir, edit(e.from, e.to));
    ASSERT_FALSE(l.result) << e.name << " loaded";
    EXPECT_EQ(l.result.status().code(), StatusCode::kInvalidArgument);
    const std::string msg = l.result.status().message();
    EXPECT_EQ(msg.rfind(l.file + ": " + e.key, 0), 0U) << msg;
    EXPECT_NE(msg.find(e.says), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;
}

INSTANTIATE_TEST_SUITE_P(
    All, BoardConfigErrors,
    ::testing::Values(
        ErrorCase{"UnknownKeyTypo", "estop = {", "estopp = {",
                  "gpio.lines.estopp: ", "unknown key (did you mean gpio.lines.estop?)"},
        ErrorCase{"UnknownKeyInlineTable", "debounce_us = 1000 }", "debounce = 1000 }",
                  "gpio.lines.estop.debounce: ", "did you mean gpio.lines.estop.debounce_us?"},
        ErrorCase{"UnknownKeyWrongTable", "format = \"yuyv\"", "format = \"yuyv\"\nexposure_us = 100",
                  "camera.exposure_us: ", "unknown key (did you mean camera.scan.exposure_us?)"},
        ErrorCase{"UnknownTable", "[usb]", "[usbb]\nx = 1\n[usb]", "usbb: ", "unknown key"},
        ErrorCase{"NotATable", "[camera.tracking]", "[camera.tracking2]",
                  "camera.tracking2: ", "did you mean camera.tracking?"},
        ErrorCase{"MissingRequired", "bus = \"socketcan:can1\"", "", "can.bus: ", "missing"},
        ErrorCase{"MissingLimit", "max_strobe_duty_permille = 300", "",
                  "limits.max_strobe_duty_permille: ", "missing (an integer 0..1000 is required)"},
        ErrorCase{"MissingChannel", ", line = 500 }", " }",
                  "limits.max_intensity_permille.line: ", "missing"},
        ErrorCase{"WrongTypeInteger", "drive_node = 5", "drive_node = \"five\"",
                  "can.drive_node: ", "must be an integer 1..127"},
        ErrorCase{"WrongTypeFloatForInteger", "width_px = 640", "width_px = 640.0",
                  "camera.width_px: ", "must be an integer"},
        ErrorCase{"WrongTypeString", "name = \"test\"", "name = 7", "board.name: ", "must be a string"},
        ErrorCase{"WrongTypeBool", "active_low = true", "active_low = 1",
                  "gpio.lines.start_button.active_low: ", "must be true or false"},
        ErrorCase{"StrobeDutyAbove1000", "max_strobe_duty_permille = 300", "max_strobe_duty_permille = 1001",
                  "limits.max_strobe_duty_permille: ", "1001 is outside 0..1000"},
        ErrorCase{"IntensityAbove1000", "coax = 700", "coax = 1500",
                  "limits.max_intensity_permille.coax: ", "1500 is outside 0..1000"},
        ErrorCase{"SpeedNegative", "max_turntable_speed_deg_per_s = 45.0",
                  "max_turntable_speed_deg_per_s = -1",
                  "limits.max_turntable_speed_deg_per_s: ", "-1 is outside 0.1..720"},
        ErrorCase{"CountsPerTurnZero", "counts_per_turn = 36000", "counts_per_turn = 0",
                  "can.counts_per_turn: ", "0 is outside 360..1073741824"},
        ErrorCase{"NodeIdsEqual", "master_node = 100", "master_node = 5",
                  "can.master_node: ", "5 equals can.drive_node"},
        ErrorCase{"ExposureLongerThanFrame", "exposure_us = 2000", "exposure_us = 20001",
                  "camera.tracking.exposure_us: ", "20001 us is longer than the frame"},
        ErrorCase{"ScanExposureLongerThanFrame", "exposure_us = 30000", "exposure_us = 40001",
                  "camera.scan.exposure_us: ", "longer than the frame"},
        ErrorCase{
            "RoiOutsideSensor", "exposure_us = 2000",
            "exposure_us = 2000\nroi = { x_px = 400, y_px = 0, width_px = 320, height_px = 240 }",
            "camera.tracking.roi: ", "x_px + width_px = 720 is outside the sensor (camera.width_px = 640)"},
        ErrorCase{"SlitOutsideImage", "slit_x_px = 320", "slit_x_px = 640",
                  "calibration.slit_x_px: ", "outside the photo image (camera.width_px = 640)"},
        ErrorCase{"SlitBandOutsideImage", "slit_x_px = 320", "slit_x_px = 638\nslit_width_px = 4",
                  "calibration.slit_x_px: ", "outside the photo image"},
        ErrorCase{"ScanFasterThanLimit", "camera_distance_mm = 800",
                  "camera_distance_mm = 800\nscan_speed_deg_per_s = 50", "calibration.scan_speed_deg_per_s: ",
                  "50 deg/s exceeds limits.max_turntable_speed_deg_per_s = 45"},
        ErrorCase{"HomingFasterThanLimit", "sync_period_us = 5000",
                  "sync_period_us = 5000\nhoming_speed_deg_per_s = 46",
                  "can.homing_speed_deg_per_s: ", "exceeds limits.max_turntable_speed_deg_per_s"},
        ErrorCase{"HeartbeatTimeout", "sync_period_us = 5000",
                  "sync_period_us = 5000\ndrive_heartbeat_ms = 200\nheartbeat_timeout_ms = 200",
                  "can.heartbeat_timeout_ms: ", "must exceed can.drive_heartbeat_ms"},
        ErrorCase{"CameraScheme", "device = \"v4l2:/dev/video7\"", "device = \"http:/x\"",
                  "camera.device: ", "unknown camera scheme 'http'"},
        ErrorCase{"CameraUrlWithoutScheme", "device = \"v4l2:/dev/video7\"", "device = \"/dev/video7\"",
                  "camera.device", "/dev/video7"},
        ErrorCase{"PixelFormat", "format = \"yuyv\"", "format = \"mjpeg\"",
                  "camera.format: ", "'mjpeg' is not one of"},
        ErrorCase{"GpioScheme", "chip = \"gpiod:gpiochip0\"", "chip = \"sysfs:gpiochip0\"",
                  "gpio.chip: ", "unknown scheme 'sysfs'"},
        ErrorCase{"GpioEstopMissing", "estop = { line = \"GPIO5\", bias = \"pull-up\", debounce_us = 1000 }",
                  "", "gpio.lines.estop: ", "mandatory"},
        ErrorCase{"GpioSameLine", "strobe = 18", "strobe = \"GPIO17\"",
                  "gpio.lines.strobe: ", "is also " /* the driver's validator, prefixed with the file */},
        ErrorCase{"GpioBias", "bias = \"pull-down\"", "bias = \"up\"",
                  "gpio.lines.start_button.bias: ", "'up' is not one of"},
        ErrorCase{"GpioDebounceOnOutput", "strobe = 18", "strobe = { line = 18, debounce_us = 5 }",
                  "gpio.lines.strobe: ", "output role"},
        ErrorCase{"GpioOffsetRange", "strobe = 18", "strobe = 70000",
                  "gpio.lines.strobe: ", "70000 is outside 0..65535"},
        ErrorCase{"ModbusBaud", "57600:8E1:7", "57601:8E1:7", "modbus.link",
                  "baud rate 57601 is not supported"},
        ErrorCase{"ModbusScheme", "rtu:/dev/ttyUSB3:57600:8E1:7", "serial:/dev/ttyUSB3", "modbus.link",
                  "unknown Modbus scheme"},
        ErrorCase{"ModbusSlaveTwice", "link = \"rtu:/dev/ttyUSB3:57600:8E1:7\"",
                  "link = \"rtu:/dev/ttyUSB3:57600:8E1:7\"\nslave_id = 8",
                  "modbus.slave_id: ", "8 differs from the slave id 7"},
        ErrorCase{"ModbusWatchdogFeed", "link = \"rtu:/dev/ttyUSB3:57600:8E1:7\"",
                  "link = \"rtu:/dev/ttyUSB3:57600:8E1:7\"\nwatchdog_ms = 100\nwatchdog_feed_ms = 100",
                  "modbus.watchdog_feed_ms: ", "shorter than modbus.watchdog_ms"},
        ErrorCase{"ModbusWatchdogOff", "link = \"rtu:/dev/ttyUSB3:57600:8E1:7\"",
                  "link = \"rtu:/dev/ttyUSB3:57600:8E1:7\"\nwatchdog_ms = 0",
                  "modbus.watchdog_ms: ", "0 is outside 10..60000"},
        ErrorCase{"CanScheme", "socketcan:can1", "vcan:can1", "can.bus: ", "unknown scheme 'vcan'"},
        ErrorCase{"HidHostSide", "hid = \"hidg:/dev/hidg1:64\"", "hid = \"hidapi:1209:e4a5\"",
                  "usb.hid: ", "host side"},
        ErrorCase{"HidReportSize", "hidg:/dev/hidg1:64", "hidg:/dev/hidg1:512", "usb.hid", "512"},
        ErrorCase{"StorageZero", "max_mb = 100", "max_mb = 0",
                  "storage.max_mb: ", "0 is outside 1..16777216"},
        ErrorCase{"FrameRateRange", "frame_rate_hz = 50.0", "frame_rate_hz = 0.5",
                  "camera.tracking.frame_rate_hz: ", "0.5 is outside 1..10000"},
        ErrorCase{"EmptyName", "name = \"test\"", "name = \"\"", "board.name: ", "must not be empty"},
        ErrorCase{
            "PhotoSameAsTracking", "[camera.scan]",
            "[camera.photo]\ndevice = \"v4l2:/dev/video7\"\nwidth_px = 640\nheight_px = 480\n[camera.scan]",
            "camera.photo.device: ", "is the tracking camera too"},
        ErrorCase{"PhotoNotTable", "format = \"yuyv\"", "format = \"yuyv\"\nphoto = 1",
                  "camera.photo: ", "must be a table"}),
    [](const ::testing::TestParamInfo<ErrorCase>& param_info) { return std::string(param_info.param.name); });

TEST(BoardConfigErrorsOther, SyntaxErrorHasLineAndColumn) {
    TempDir dir;
    auto l = load_text(dir, edit("drive_node = 5", "drive_node = = 5"));
    ASSERT_FALSE(l.result);
    const std::string msg = l.result.status().message();
    // drive_node is on line 33 of kBase; the second '=' is at column 14.
    EXPECT_EQ(msg.rfind(l.file + ":33:14: ", 0), 0U) << msg;
}

TEST(BoardConfigErrorsOther, NoSuchFile) {
    TempDir dir;
    const std::string path = (dir.path() / "nope.toml").string();
    auto c = load_board_config(path);
    ASSERT_FALSE(c);
    EXPECT_EQ(c.status().code(), StatusCode::kNotFound);
    EXPECT_EQ(c.status().message().rfind(path + ": no such board file", 0), 0U) << c.status().message();
}

TEST(BoardConfigErrorsOther, UnknownKeyReportedBeforeTheMissingKeyItCauses) {
    // "estopp" leaves estop missing too; the typo is the useful message.
    TempDir dir;
    auto l = load_text(dir, edit("estop = {", "estopp = {"));
    ASSERT_FALSE(l.result);
    EXPECT_EQ(l.result.status().message(),
              l.file + ": gpio.lines.estopp: unknown key (did you mean gpio.lines.estop?)");
}

TEST(BoardConfigErrorsOther, EarliestUnknownKeyWins) {
    TempDir dir;
    std::string text = edit("camera_distance_mm = 800", "camera_distance_mm = 800\nzzz = 1");
    text = edit("[board]", "[board]\nnmae = \"x\"", text);
    auto l = load_text(dir, text);
    ASSERT_FALSE(l.result);
    EXPECT_EQ(
        l.result.status().message().rfind(l.file + ": board.nmae: unknown key (did you mean board.name?)", 0),
        0U)
        << l.result.status().message();
}

TEST(BoardConfigErrorsOther, SimTableIsLeftToEmaskSim) {
    TempDir dir;
    auto l = load_text(dir, std::string(kBase) + "\n[sim]\nanything = 1\nnested = { x = 2 }\n");
    ASSERT_TRUE(l.result) << error_of(l);
    EXPECT_TRUE(l.result->simulated);
    auto plain = load_text(dir, kBase, "plain.toml");
    ASSERT_TRUE(plain.result) << error_of(plain);
    EXPECT_FALSE(plain.result->simulated);
}

// ---- describe and JSON -------------------------------------------------------------

TEST(BoardConfigDescribe, NamesDevicesAndLimits) {
    auto c = load_board_config(kSource + "/boards/rpi5-gs/board.toml");
    ASSERT_TRUE(c) << c.status().message();
    const std::string d = describe(*c);
    EXPECT_NE(d.find("board rpi5-gs: "), std::string::npos) << d;
    EXPECT_NE(d.find("imx296"), std::string::npos) << d;
    EXPECT_NE(d.find("imx477"), std::string::npos) << d;
    EXPECT_NE(d.find("1456x1088 yuv420"), std::string::npos) << d;
    EXPECT_NE(d.find("    estop            GPIO5 pull-up debounce 1000 us\n"), std::string::npos) << d;
    EXPECT_NE(d.find("rtu:/dev/ttyUSB0:115200:8N1:1"), std::string::npos) << d;
    EXPECT_NE(d.find("intensity coax/photo/line 800/1000/600 permille"), std::string::npos) << d;
    EXPECT_NE(d.find("2048 columns/turn at 36 deg/s (10.0 s a turn)"), std::string::npos) << d;
    EXPECT_NE(d.find("5.12 panorama columns per scan frame"), std::string::npos) << d;
}

TEST(BoardConfigJson, RoundTripsEveryBoard) {
    for (const char* board : {"sim", "sim-fast", "rpi5-gs", "rpi4-uvc"}) {
        SCOPED_TRACE(board);
        auto c = load_board_config(kSource + "/boards/" + board + "/board.toml");
        ASSERT_TRUE(c) << c.status().message();
        const nlohmann::json j = board_config_to_json(*c);
        EXPECT_EQ(j.at("format"), "emask-board-config");
        EXPECT_EQ(j.at("version"), 1);
        auto back = board_config_from_json(j, "metadata.json");
        ASSERT_TRUE(back) << back.status().message();
        EXPECT_EQ(board_config_to_json(*back), j);
        EXPECT_EQ(describe(*back), describe(*c));
    }
}

TEST(BoardConfigJson, ReadsEveryFieldBack) {
    TempDir dir;
    auto l = load_text(dir, kBase);
    ASSERT_TRUE(l.result) << error_of(l);
    nlohmann::json j = board_config_to_json(*l.result);
    // Change values in the JSON: the struct read back must follow them.
    j["camera"]["tracking"]["exposure_us"] = 1234;
    j["gpio"]["lines"]["strobe"]["line"] = 21;
    j["can"]["drive_node"] = 9;
    j["modbus"]["url"] = "tcp:127.0.0.1:1502:4";
    j["limits"]["max_intensity_permille"]["photo"] = 111;
    j["calibration"]["slit_x_px"] = 100.25;
    auto back = board_config_from_json(j, "metadata.json");
    ASSERT_TRUE(back) << back.status().message();
    EXPECT_EQ(back->camera.tracking.exposure_us, std::optional<std::uint32_t>(1234));
    EXPECT_EQ(back->gpio.lines.find(GpioRole::kStrobe)->line.offset, std::optional<std::uint32_t>(21));
    EXPECT_EQ(back->can.turntable.node_id, 9);
    EXPECT_EQ(back->modbus.link.transport, drivers::ModbusTransport::kTcp);
    EXPECT_EQ(back->modbus.link.slave_id, 4);
    EXPECT_EQ(back->limits.max_intensity_permille[1], 111);
    EXPECT_DOUBLE_EQ(back->calibration.slit_x_px, 100.25);
    EXPECT_EQ(back->gpio.lines.find(GpioRole::kEstop)->debounce_us, 1000U);
    EXPECT_EQ(back->usb.report_size, protocol::hid::ReportSize::kFullSpeed);
}

TEST(BoardConfigJson, Errors) {
    TempDir dir;
    auto l = load_text(dir, kBase);
    ASSERT_TRUE(l.result) << error_of(l);
    const nlohmann::json good = board_config_to_json(*l.result);

    nlohmann::json j = good;
    j["can"].erase("counts_per_turn");
    auto missing = board_config_from_json(j, "m.json");
    ASSERT_FALSE(missing);
    EXPECT_EQ(missing.status().message(), "m.json: can.counts_per_turn: missing");

    j = good;
    j["storage"]["max_sessions"] = "many";
    auto type = board_config_from_json(j, "m.json");
    ASSERT_FALSE(type);
    EXPECT_EQ(type.status().message(), "m.json: storage.max_sessions: must be an integer");

    j = good;
    j["can"]["drive_node"] = 300;
    auto overflow = board_config_from_json(j, "m.json");
    ASSERT_FALSE(overflow);
    EXPECT_NE(overflow.status().message().find("can.drive_node: 300 does not fit"), std::string::npos);

    j = good;
    j["version"] = 2;
    auto version = board_config_from_json(j, "m.json");
    ASSERT_FALSE(version);
    EXPECT_NE(version.status().message().find("version: 2 is not 1"), std::string::npos);

    j = good;
    j["camera"]["tracking"]["exposure_us"] = 50'000;  // validation runs on JSON too
    auto invalid = board_config_from_json(j, "m.json");
    ASSERT_FALSE(invalid);
    EXPECT_NE(
        invalid.status().message().find("camera.tracking.exposure_us: 50000 us is longer than the frame"),
        std::string::npos)
        << invalid.status().message();

    j = good;
    j["camera"]["tracking_camera"]["url"] = "ftp:x";
    auto scheme = board_config_from_json(j, "m.json");
    ASSERT_FALSE(scheme);
    EXPECT_NE(scheme.status().message().find("unknown camera scheme 'ftp'"), std::string::npos);
}

}  // namespace
}  // namespace emask::firmware
