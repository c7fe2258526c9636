// emask-hw light, run as a child process against a light controller the test
// starts itself (LightSim over loopback TCP), and against nothing at all.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <string>
#include <vector>

#include "emask/drivers/clock.hpp"
#include "emask/drivers/unique_fd.hpp"
#include "light_sim.hpp"

extern char** environ;

namespace emask::drivers {
namespace {

namespace pm = protocol::modbus;
using testing::LightSim;

struct ToolRun {
    int exit_code = -1;
    std::string out;
    std::string err;
    double took_ms = 0;
};

std::string drain(int fd) {
    std::string text;
    char buf[4096];
    ssize_t n = 0;
    while ((n = ::read(fd, buf, sizeof buf)) > 0) text.append(buf, static_cast<std::size_t>(n));
    return text;
}

// Runs emask-hw with `args`; stdout and stderr are captured (they are small).
ToolRun run_hw(const std::vector<std::string>& args) {
    int out_pipe[2];
    int err_pipe[2];
    if (::pipe2(out_pipe, O_CLOEXEC) != 0 || ::pipe2(err_pipe, O_CLOEXEC) != 0) return {};
    UniqueFd out_r(out_pipe[0]), out_w(out_pipe[1]), err_r(err_pipe[0]), err_w(err_pipe[1]);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, out_w.get(), 1);
    posix_spawn_file_actions_adddup2(&actions, err_w.get(), 2);
    std::vector<std::string> argv_s = {EMASK_HW_PATH};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    ToolRun run;
    const MonotonicUs t0 = monotonic_now_us();
    pid_t pid = -1;
    const int rc = ::posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (rc != 0) {
        run.err = "posix_spawn failed";
        return run;
    }
    out_w.reset();
    err_w.reset();
    run.out = drain(out_r.get());
    run.err = drain(err_r.get());
    int status = 0;
    ::waitpid(pid, &status, 0);
    run.took_ms = static_cast<double>(monotonic_now_us() - t0) / 1000.0;
    run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return run;
}

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST(LightCli, NoServerFailsNamingTheUrl) {
    std::uint16_t port = 0;
    {
        auto probe = LightSim::tcp();
        port = probe->server().port();
    }  // closed again: nothing listens there
    const std::string url = "tcp:127.0.0.1:" + std::to_string(port) + ":1";
    ToolRun r = run_hw({"light", "--modbus", url, "status"});
    EXPECT_NE(r.exit_code, 0);
    EXPECT_TRUE(has(r.err, "light: ")) << r.err;
    EXPECT_TRUE(has(r.err, url)) << r.err;
    EXPECT_TRUE(has(r.err, "refused")) << r.err;
    EXPECT_EQ(r.out, "");
}

TEST(LightCli, SilentControllerReportsNoAnswerWithinTheTimeout) {
    auto sim = LightSim::tcp();
    sim->set_silent(true);
    ToolRun r = run_hw({"light", "--modbus", sim->url(), "--timeout-ms", "200", "status"});
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_EQ(r.err, "light: no answer from " + sim->url() +
                         " within 200 ms (is the controller powered? wiring: see docs/board-bringup.md)\n");
    EXPECT_GE(r.took_ms, 195.0);
    EXPECT_LE(r.took_ms, 1500.0);
}

TEST(LightCli, MissingSerialDeviceAndBadUrlsAreNamed) {
    ToolRun r = run_hw({"light", "--modbus", "rtu:/dev/ttyNOPE:115200:8N1:1", "status"});
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_TRUE(has(r.err, "/dev/ttyNOPE")) << r.err;
    EXPECT_TRUE(has(r.err, "--modbus")) << r.err;
    r = run_hw({"light", "--modbus", "rtu:/dev/ttyUSB0:14400:8N1:1", "status"});
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_TRUE(has(r.err, "14400")) << r.err;
}

TEST(LightCli, StatusAgainstARealServer) {
    auto sim = LightSim::tcp();
    pm::ControllerStatus status;
    status.firmware = {1, 4};
    status.channel(pm::LightChannel::kPhoto).temperature_0p1c = 412;
    status.channel(pm::LightChannel::kPhoto).faults.led_open = true;
    sim->set_status(status);
    ToolRun r = run_hw({"light", "--modbus", sim->url(), "status"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(has(r.out, "device 0x4C43, firmware 1.4")) << r.out;
    EXPECT_TRUE(has(r.out, "watchdog: off")) << r.out;
    EXPECT_TRUE(has(r.out, "coax  off")) << r.out;
    EXPECT_TRUE(has(r.out, "41.2 degC, faults: led-open")) << r.out;
    EXPECT_TRUE(has(r.out, "line ")) << r.out;
    EXPECT_EQ(sim->server().writes().size(), 0U) << "status must not write anything";
}

TEST(LightCli, SetOffAndStrobeChangeTheController) {
    auto sim = LightSim::tcp();
    ToolRun r = run_hw({"light", "--modbus", sim->url(), "set", "photo", "400"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(sim->settings().channel(pm::LightChannel::kPhoto).enabled);
    EXPECT_EQ(sim->settings().channel(pm::LightChannel::kPhoto).intensity_permille, 400);

    r = run_hw({"light", "--modbus", sim->url(), "strobe", "line", "250"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(sim->settings().channel(pm::LightChannel::kLine).strobe_mode, pm::StrobeMode::kTriggeredPulse);
    EXPECT_EQ(sim->settings().channel(pm::LightChannel::kLine).strobe_width_us, 250U);

    r = run_hw({"light", "--modbus", sim->url(), "off", "photo"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_FALSE(sim->settings().channel(pm::LightChannel::kPhoto).enabled);
    EXPECT_EQ(sim->settings().watchdog_timeout_ms, 0) << "the tool leaves the watchdog alone";

    r = run_hw({"light", "--modbus", sim->url(), "set", "photo", "1001"});
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_TRUE(has(r.err, "0..1000")) << r.err;
    r = run_hw({"light", "--modbus", sim->url(), "off", "flash"});
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_TRUE(has(r.err, "unknown channel \"flash\"")) << r.err;
}

}  // namespace
}  // namespace emask::drivers
