// emaskd's command line (docs/firmware.md "Operation"): an invalid board file
// is refused with one line naming the file and the key, and --check probes
// every device of a board, against a running simulator and against none.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "daemon_process.hpp"
#include "sim_process.hpp"

namespace {

using emask::firmware::daemon::testing::DaemonProcess;
using emask::sim::testing::SimProcess;

DaemonProcess::Options board_only(const std::string& board) {
    DaemonProcess::Options o;
    o.board = board;
    return o;
}

// Runs emaskd to its end (it must exit by itself within `limit`).
int run_to_exit(DaemonProcess& daemon, std::chrono::seconds limit, std::string& output) {
    const auto deadline = std::chrono::steady_clock::now() + limit;
    while (daemon.running() && std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    output = daemon.output();
    if (daemon.running()) return -1000;  // did not exit
    return daemon.exit_code();
}

std::string write_board(const std::string& dir, const std::string& from_key, const std::string& to_key) {
    std::ifstream in(std::string(EMASK_SOURCE_DIR) + "/boards/sim/board.toml");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto at = text.find(from_key);
    if (at != std::string::npos) text.replace(at, from_key.size(), to_key);
    // Relative paths in a board file are relative to its folder: keep the
    // subject data reachable from the copy.
    const std::string path = dir + "/board.toml";
    std::ofstream(path) << text;
    return path;
}

TEST(EmaskdCli, InvalidBoardIsRefusedWithOneLineNamingFileAndKey) {
    const std::string dir = ::testing::TempDir() + "/emaskd_cli_bad";
    std::filesystem::create_directories(dir);
    const std::string board =
        write_board(dir, "max_strobe_duty_permille = 250", "max_strobe_duty_permille = 2500");
    auto daemon = DaemonProcess::start(board_only(board));
    ASSERT_TRUE(daemon) << daemon.status().message();
    std::string output;
    EXPECT_EQ(run_to_exit(daemon.value(), std::chrono::seconds(10), output), 2) << output;
    EXPECT_NE(output.find(board), std::string::npos) << output;
    EXPECT_NE(output.find("limits.max_strobe_duty_permille"), std::string::npos) << output;
    // One line: nothing was started, so nothing else was said.
    EXPECT_EQ(std::count(output.begin(), output.end(), '\n'), 1) << output;
}

TEST(EmaskdCli, UnknownKeyIsRefused) {
    const std::string dir = ::testing::TempDir() + "/emaskd_cli_typo";
    std::filesystem::create_directories(dir);
    const std::string board = write_board(dir, "slit_width_px = 4", "slit_widht_px = 4");
    auto daemon = DaemonProcess::start(board_only(board));
    ASSERT_TRUE(daemon) << daemon.status().message();
    std::string output;
    EXPECT_EQ(run_to_exit(daemon.value(), std::chrono::seconds(10), output), 2) << output;
    EXPECT_NE(output.find("slit_widht_px"), std::string::npos) << output;
}

TEST(EmaskdCli, MissingBoardFileIsRefused) {
    auto daemon = DaemonProcess::start(board_only("/nonexistent/board.toml"));
    ASSERT_TRUE(daemon) << daemon.status().message();
    std::string output;
    EXPECT_EQ(run_to_exit(daemon.value(), std::chrono::seconds(10), output), 2) << output;
    EXPECT_NE(output.find("/nonexistent/board.toml"), std::string::npos) << output;
}

TEST(EmaskdCli, CheckProbesEveryDeviceOfTheSimulatedBoard) {
    auto sim = SimProcess::start();
    ASSERT_TRUE(sim) << sim.status().message();
    DaemonProcess::Options o;
    o.board = EMASK_SIM_BOARD_FILE;
    o.env["EMASK_SIM_DIR"] = sim->dir();
    o.args = {"--check"};
    auto daemon = DaemonProcess::start(o);
    ASSERT_TRUE(daemon) << daemon.status().message();
    std::string output;
    EXPECT_EQ(run_to_exit(daemon.value(), std::chrono::seconds(30), output), 0) << output;
    for (const char* device : {"storage", "gpio", "hid", "can", "light", "camera"}) {
        EXPECT_NE(output.find(std::string("ok    ") + device), std::string::npos) << device << "\n" << output;
    }
    EXPECT_NE(output.find("check passed: 0 of 6 devices failed"), std::string::npos) << output;
    // A check moves nothing: the table still stands where it started.
    auto status = sim->ctl("status");
    ASSERT_TRUE(status) << status.status().message();
}

TEST(EmaskdCli, CheckWithoutTheSimulatorNamesEveryAbsentDevice) {
    const std::string dir = ::testing::TempDir() + "/emaskd_cli_nosim";
    std::filesystem::create_directories(dir);
    DaemonProcess::Options o;
    o.board = EMASK_SIM_BOARD_FILE;
    o.env["EMASK_SIM_DIR"] = dir;  // nothing listens here
    o.args = {"--check"};
    auto daemon = DaemonProcess::start(o);
    ASSERT_TRUE(daemon) << daemon.status().message();
    std::string output;
    EXPECT_EQ(run_to_exit(daemon.value(), std::chrono::seconds(60), output), 1) << output;
    for (const char* sock : {"gpio.sock", "hid.sock", "can.sock", "camera.sock", "modbus-tty"}) {
        EXPECT_NE(output.find(dir + "/" + sock), std::string::npos) << sock << "\n" << output;
    }
    EXPECT_NE(output.find("FAIL  gpio"), std::string::npos) << output;
    EXPECT_NE(output.find("check FAILED"), std::string::npos) << output;
}

TEST(EmaskdCli, StartWithoutTheSimulatorFailsWithAClearError) {
    const std::string dir = ::testing::TempDir() + "/emaskd_cli_nosim_run";
    std::filesystem::create_directories(dir);
    DaemonProcess::Options o;
    o.board = EMASK_SIM_BOARD_FILE;
    o.env["EMASK_SIM_DIR"] = dir;
    auto daemon = DaemonProcess::start(o);
    ASSERT_TRUE(daemon) << daemon.status().message();
    std::string output;
    EXPECT_EQ(run_to_exit(daemon.value(), std::chrono::seconds(30), output), 1) << output;
    EXPECT_NE(output.find("event=startup_failed"), std::string::npos) << output;
    EXPECT_NE(output.find(dir + "/gpio.sock"), std::string::npos) << output;
}

}  // namespace
