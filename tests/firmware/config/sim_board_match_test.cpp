// boards/sim/board.toml is read by two programs: emaskd (through
// emask_firmware_config) and emask-sim (tests/sim/app/sim_config.cpp). Both
// must arrive at the same sockets, ids and calibration, or the daemon talks
// to nothing.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <string>

#include "emask/drivers/hid_url.hpp"
#include "emask/firmware/board_config.hpp"
#include "sim_config.hpp"

namespace emask::firmware {
namespace {

namespace fs = std::filesystem;

// The path field of a simulator URL (simcan:PATH -> PATH).
std::string path_of(const drivers::DeviceUrl& url) { return url.field(0); }

class SimBoardMatch : public ::testing::TestWithParam<bool> {};

// Param: whether EMASK_SIM_DIR is set (the default path vs a private one).
TEST_P(SimBoardMatch, SameEndpointsAndCalibrationAsEmaskSim) {
    std::string tmpl = (fs::temp_directory_path() / "emask-config-sim-XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    if (GetParam())
        ::setenv("EMASK_SIM_DIR", tmpl.c_str(), 1);
    else
        ::unsetenv("EMASK_SIM_DIR");
    const std::string board = std::string(EMASK_SOURCE_DIR) + "/boards/sim/board.toml";
    auto ours = load_board_config(board);
    auto sim = sim::app::load_sim_config(board);
    ::unsetenv("EMASK_SIM_DIR");
    fs::remove_all(tmpl);
    ASSERT_TRUE(ours) << ours.status().message();
    ASSERT_TRUE(sim) << sim.status().message();

    const std::string dir = GetParam() ? tmpl : "/tmp/emask-sim";
    EXPECT_EQ(sim->camera_path, dir + "/camera.sock");  // the expansion really happened
    EXPECT_EQ(path_of(ours->camera.tracking_camera.device), sim->camera_path);
    EXPECT_EQ(path_of(ours->gpio.chip), sim->gpio_path);
    EXPECT_EQ(path_of(ours->can.bus), sim->can_path);
    EXPECT_EQ(ours->usb.path, sim->hid_path);
    EXPECT_EQ(ours->modbus.link.device, sim->modbus_rtu_link);
    EXPECT_EQ(ours->modbus.link.baud, static_cast<int>(sim->modbus_baud));
    EXPECT_EQ(ours->modbus.link.slave_id, sim->modbus_slave_id);
    EXPECT_EQ(ours->can.turntable.node_id, sim->drive_node);
    EXPECT_EQ(ours->can.turntable.counts_per_turn, sim->counts_per_turn);
    EXPECT_EQ(ours->camera.tracking_camera.width_px, sim->sensor_width_px);
    EXPECT_EQ(ours->camera.tracking_camera.height_px, sim->sensor_height_px);
    EXPECT_DOUBLE_EQ(ours->calibration.slit_x_px, sim->slit_x_px);
    EXPECT_DOUBLE_EQ(ours->calibration.principal_y_px, sim->principal_y_px);
    EXPECT_DOUBLE_EQ(ours->calibration.px_per_mm, sim->px_per_mm);
    EXPECT_DOUBLE_EQ(ours->calibration.camera_distance_mm, sim->camera_distance_mm);
    // The HID report size the daemon uses is the one emask-sim's link serves.
    EXPECT_EQ(ours->usb.report_size == protocol::hid::ReportSize::kHighSpeed, sim->hid_speed == "high");
}

INSTANTIATE_TEST_SUITE_P(Env, SimBoardMatch, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& param_info) {
                             return param_info.param ? std::string("PrivateDir") : std::string("DefaultDir");
                         });

}  // namespace
}  // namespace emask::firmware
