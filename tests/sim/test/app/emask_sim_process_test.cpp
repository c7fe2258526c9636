// emask-sim as a process: start-up, endpoints file, control, errors, --help.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <thread>

#include "emask/sim/faults.hpp"
#include "sim_process.hpp"

namespace emask::sim::testing {
namespace {

// Runs a command line, returning its exit code and its output (stdout + stderr).
int run(const std::string& command, std::string& output) {
    output.clear();
    FILE* p = ::popen((command + " 2>&1").c_str(), "r");
    if (p == nullptr) return -1;
    std::array<char, 4096> buf{};
    std::size_t n = 0;
    while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) output.append(buf.data(), n);
    const int status = ::pclose(p);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(EmaskSimProcess, StartsPublishesEndpointsAndObeysControl) {
    auto sim = SimProcess::start({"--seed", "7", "--fault", "can.delay=3"});
    ASSERT_TRUE(sim) << sim.status().message();
    EXPECT_EQ(sim->endpoint("seed"), "7");
    EXPECT_EQ(sim->endpoint("ctl"), sim->dir() + "/ctl.sock");
    EXPECT_TRUE(std::filesystem::exists(sim->endpoint("ctl")));

    auto faults = sim->ctl("faults");
    ASSERT_TRUE(faults) << faults.status().message();
    ASSERT_GE(faults->size(), 2U);
    EXPECT_EQ((*faults)[1], "can.delay 3");  // the --fault at start took effect
    auto bad = sim->ctl("fault can.delay lots");
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.status().message().find("not an integer"), std::string::npos);

    std::string out;
    EXPECT_EQ(run(std::string(EMASK_SIM_BINARY) + " ctl --ctl " + sim->endpoint("ctl") + " status", out), 0);
    EXPECT_NE(out.find("turntable "), std::string::npos) << out;
    EXPECT_EQ(
        run(std::string(EMASK_SIM_BINARY) + " ctl --ctl " + sim->endpoint("ctl") + " fault can.drop -1", out),
        1);
    EXPECT_NE(out.find("out of range 0..100"), std::string::npos) << out;

    ASSERT_TRUE(sim->ctl("quit"));
    // It stops by itself after quit and cleans its sockets up.
    for (int i = 0; i < 500 && std::filesystem::exists(sim->dir() + "/endpoints.json"); ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    EXPECT_FALSE(std::filesystem::exists(sim->dir() + "/endpoints.json"));
    EXPECT_EQ(sim->stop(), 0) << sim->output();
    EXPECT_FALSE(std::filesystem::exists(sim->dir() + "/ctl.sock"));
}

TEST(EmaskSimProcess, RefusesBadStartupInputWithOneClearLine) {
    std::string out;
    EXPECT_EQ(run(std::string(EMASK_SIM_BINARY) + " --board /nonexistent/board.toml", out), 2);
    EXPECT_NE(out.find("/nonexistent/board.toml: no such board file"), std::string::npos) << out;
    EXPECT_EQ(run(std::string(EMASK_SIM_BINARY) + " --board " EMASK_SIM_BOARD_FILE " --fault warp=9", out),
              2);
    EXPECT_NE(out.find("unknown fault 'warp'"), std::string::npos) << out;
    EXPECT_EQ(run(std::string(EMASK_SIM_BINARY) + " --board " EMASK_SIM_BOARD_FILE " --scene moon", out), 2);
    EXPECT_NE(out.find("--scene"), std::string::npos) << out;
    EXPECT_EQ(
        run(std::string(EMASK_SIM_BINARY) + " --board " EMASK_SIM_BOARD_FILE " --modbus-tcp 8.8.8.8:502",
            out),
        2);
    EXPECT_NE(out.find("not a loopback"), std::string::npos) << out;
}

TEST(EmaskSimProcess, HelpDocumentsEveryFaultAndEndpointFlag) {
    std::string out;
    ASSERT_EQ(run(std::string(EMASK_SIM_BINARY) + " --help", out), 0);
    for (const FaultInfo& f : fault_catalogue())
        EXPECT_NE(out.find(std::string(f.name)), std::string::npos) << f.name;
    for (const char* flag : {"--modbus-tcp", "--modbus-rtu-link", "--can", "--camera", "--gpio", "--hid",
                             "--ctl", "--seed", "--board", "--truth"})
        EXPECT_NE(out.find(flag), std::string::npos) << flag;
}

}  // namespace
}  // namespace emask::sim::testing
