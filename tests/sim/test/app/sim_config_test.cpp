#include "sim_config.hpp"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <sys/socket.h>
#include <sys/un.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "control_server.hpp"
#include "emask/sim/world.hpp"

namespace emask::sim::app {
namespace {

namespace fs = std::filesystem;

class SimConfigTest : public ::testing::Test {
protected:
    void SetUp() override {
        char tmpl[] = "/tmp/emask-simcfg-XXXXXX";
        ASSERT_NE(::mkdtemp(tmpl), nullptr);
        dir_ = tmpl;
    }
    void TearDown() override { fs::remove_all(dir_); }
    std::string write(const std::string& text) {
        const std::string path = (dir_ / "board.toml").string();
        std::ofstream(path) << text;
        return path;
    }
    static std::string minimal(const std::string& extra = "") {
        return "[camera]\ndevice = \"simcam:run/cam.sock\"\n"
               "[gpio]\nchip = \"simgpio:/abs/gpio.sock\"\n"
               "[modbus]\nlink = \"rtu:run/tty:57600\"\n"
               "[can]\nbus = \"simcan:run/can.sock\"\n"
               "[usb]\nhid = \"hidsock:run/hid.sock:64\"\n"
               "[sim]\nctl = \"run/ctl.sock\"\n" +
               extra;
    }
    fs::path dir_;
};

TEST_F(SimConfigTest, ReadsTheSimulatorUrlsRelativeToTheBoardFile) {
    auto c = load_sim_config(write(minimal("modbus_tcp = \"127.0.0.1:1502\"\nscene = \"tracking\"\n")));
    ASSERT_TRUE(c) << c.status().message();
    EXPECT_EQ(c->camera_path, (dir_ / "run/cam.sock").string());
    EXPECT_EQ(c->gpio_path, "/abs/gpio.sock");
    EXPECT_EQ(c->hid_path, (dir_ / "run/hid.sock").string());  // the :64 belongs to the ends
    EXPECT_EQ(c->modbus_rtu_link, (dir_ / "run/tty").string());
    EXPECT_EQ(c->modbus_baud, 57600U);
    EXPECT_EQ(c->ctl_path, (dir_ / "run/ctl.sock").string());
    EXPECT_EQ(c->modbus_tcp_port, 1502);
    EXPECT_EQ(c->scene, "tracking");
}

// The kernel-in-the-loop board (boards/sim-kernel): three devices may be the
// kernel's, kept as URLs, with no simulator socket for them; a kernel scheme
// on another key, or with no device, is still refused.
TEST_F(SimConfigTest, KernelDevicesAreKeptAsUrlsOnlyWhereTheKernelCanStandIn) {
    std::string text = minimal();
    text.replace(text.find("\"simcam:run/cam.sock\""), 21, "\"v4l2:/dev/video0\"");
    text.replace(text.find("\"simcan:run/can.sock\""), 21, "\"socketcan:vcan0\"");
    text.replace(text.find("\"hidsock:run/hid.sock:64\""), 25, "\"hidg:/dev/hidg0:1024\"");
    auto c = load_sim_config(write(text));
    ASSERT_TRUE(c) << c.status().message();
    EXPECT_EQ(c->camera_kernel_url, "v4l2:/dev/video0");
    EXPECT_EQ(c->can_kernel_url, "socketcan:vcan0");
    EXPECT_EQ(c->hid_kernel_url, "hidg:/dev/hidg0:1024");
    EXPECT_TRUE(c->camera_path.empty());
    EXPECT_TRUE(c->can_path.empty());
    EXPECT_TRUE(c->hid_path.empty());
    EXPECT_EQ(c->gpio_path, "/abs/gpio.sock");  // still the simulator's

    auto plain = load_sim_config(write(minimal()));
    ASSERT_TRUE(plain) << plain.status().message();
    EXPECT_TRUE(plain->can_kernel_url.empty());
    EXPECT_TRUE(plain->camera_kernel_url.empty());
    EXPECT_TRUE(plain->hid_kernel_url.empty());

    std::string gpio = minimal();
    gpio.replace(gpio.find("\"simgpio:/abs/gpio.sock\""), 24, "\"gpiod:gpiochip0\"");
    auto refused = load_sim_config(write(gpio));
    ASSERT_FALSE(refused);
    EXPECT_NE(refused.status().message().find("gpio.chip"), std::string::npos) << refused.status().message();

    std::string empty = minimal();
    empty.replace(empty.find("\"simcan:run/can.sock\""), 21, "\"socketcan:\"");
    auto no_device = load_sim_config(write(empty));
    ASSERT_FALSE(no_device);
    EXPECT_NE(no_device.status().message().find("names no device"), std::string::npos)
        << no_device.status().message();
}

TEST_F(SimConfigTest, TheShippedKernelBoardLoads) {
    auto c = load_sim_config(EMASK_SOURCE_DIR "/boards/sim-kernel/board.toml");
    ASSERT_TRUE(c) << c.status().message();
    EXPECT_EQ(c->can_kernel_url, "socketcan:vcan0");
    EXPECT_EQ(c->hid_kernel_url, "hidg:/dev/hidg0:1024");
    EXPECT_EQ(c->camera_kernel_url, "v4l2:/dev/video0");
}

TEST_F(SimConfigTest, TheShippedSimBoardLoads) {
    ::setenv("EMASK_SIM_DIR", "/tmp/emask-simcfg-shipped", 1);
    auto c = load_sim_config(std::string(EMASK_SOURCE_DIR) + "/boards/sim/board.toml");
    ::unsetenv("EMASK_SIM_DIR");
    ASSERT_TRUE(c) << c.status().message();
    EXPECT_EQ(c->can_path, "/tmp/emask-simcfg-shipped/can.sock");
    EXPECT_EQ(c->counts_per_turn, 1U << 20);
    EXPECT_TRUE(fs::is_directory(c->subject_dir)) << c->subject_dir;
}

TEST_F(SimConfigTest, ErrorsNameTheFileAndTheKey) {
    const auto message = [&](const std::string& text) {
        auto c = load_sim_config(write(text));
        EXPECT_FALSE(c);
        return c ? std::string() : c.status().message();
    };
    const auto with_camera = [&](const std::string& value) {
        std::string text = minimal();
        text.replace(text.find("\"simcam:run/cam.sock\""), 21, value);
        return text;
    };
    std::string m = message(with_camera("\"libcamera:0\""));
    EXPECT_NE(m.find("board.toml: camera.device"), std::string::npos) << m;
    EXPECT_NE(m.find("not a simulator URL"), std::string::npos) << m;
    m = message(minimal("scene = \"moon\"\n"));
    EXPECT_NE(m.find("sim.scene"), std::string::npos) << m;
    m = message(minimal("modbus_tcp = \"10.0.0.1:502\"\n"));
    EXPECT_NE(m.find("not a loopback"), std::string::npos) << m;
    m = message("[camera\n");
    EXPECT_NE(m.find("board.toml:1:"), std::string::npos) << m;  // line and column of the syntax error
    m = message(minimal() + "[extra]\n[can]\n");                 // redefined table
    EXPECT_NE(m.find("board.toml:"), std::string::npos) << m;
    m = message(minimal("truth_dir = \"${EMASK_SURELY_UNSET_VAR}\"\n"));
    EXPECT_NE(m.find("EMASK_SURELY_UNSET_VAR is not set"), std::string::npos) << m;
    m = message(with_camera("5"));
    EXPECT_NE(m.find("camera.device: must be a string"), std::string::npos) << m;
    auto missing = load_sim_config((dir_ / "nope.toml").string());
    ASSERT_FALSE(missing);
    EXPECT_NE(missing.status().message().find("no such board file"), std::string::npos);
}

TEST(ExpandEnv, SubstitutesWithDefaults) {
    ::setenv("EMASK_T_A", "alpha", 1);
    ::unsetenv("EMASK_T_B");
    EXPECT_EQ(*expand_env("x/${EMASK_T_A}/y", "k"), "x/alpha/y");
    EXPECT_EQ(*expand_env("${EMASK_T_B:-/tmp/d}/s", "k"), "/tmp/d/s");
    EXPECT_EQ(*expand_env("${EMASK_T_A:-zzz}", "k"), "alpha");
    EXPECT_EQ(*expand_env("no vars $HOME", "k"), "no vars $HOME");
    EXPECT_FALSE(expand_env("${EMASK_T_A", "k"));
    EXPECT_FALSE(expand_env("${}", "k"));
    EXPECT_FALSE(expand_env("${EMASK_T_B}", "k"));
}

TEST(TcpEndpoint, AcceptsLoopbackOnly) {
    std::string host;
    std::uint16_t port = 1;
    ASSERT_TRUE(parse_tcp_endpoint("127.0.0.1:0", "x", host, port));
    EXPECT_EQ(port, 0);
    ASSERT_TRUE(parse_tcp_endpoint("127.1.2.3:65535", "x", host, port));
    EXPECT_EQ(port, 65535);
    EXPECT_FALSE(parse_tcp_endpoint("127.0.0.1:65536", "x", host, port));
    EXPECT_FALSE(parse_tcp_endpoint("0.0.0.0:502", "x", host, port));
    EXPECT_FALSE(parse_tcp_endpoint("localhost", "x", host, port));
}

TEST(ControlCommands, RunFaultsStatusAndQuit) {
    World world(3);
    std::vector<std::string> reply;
    bool quit = false;
    ASSERT_TRUE(run_control_command(world, "fault can.delay 7", reply, quit));
    EXPECT_EQ(world.faults.can_delay_ms.load(), 7U);
    ASSERT_TRUE(run_control_command(world, "status", reply, quit));
    ASSERT_EQ(reply.size(), 5U);
    EXPECT_EQ(reply[0].rfind("turntable ", 0), 0U);
    EXPECT_NE(reply[4].find("ESTOP=0"), std::string::npos);
    reply.clear();
    ASSERT_TRUE(run_control_command(world, "faults", reply, quit));
    EXPECT_NE(reply[1].find("can.delay 7"), std::string::npos);
    EXPECT_FALSE(run_control_command(world, "launch", reply, quit));
    EXPECT_FALSE(quit);
    ASSERT_TRUE(run_control_command(world, "quit", reply, quit));
    EXPECT_TRUE(quit);
}

TEST(ControlServer, AnswersOverTheSocket) {
    World world(3);
    char tmpl[] = "/tmp/emask-ctl-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    const std::string path = std::string(tmpl) + "/ctl.sock";
    bool quit_called = false;
    {
        auto server = ControlServer::start(world, path, [&] { quit_called = true; });
        ASSERT_TRUE(server) << server.status().message();
        auto second = ControlServer::start(world, path, {});
        ASSERT_FALSE(second);
        EXPECT_EQ(second.status().code(), drivers::StatusCode::kBusy);

        auto ok = send_control_command(path, "fault gpio.estop on");
        ASSERT_TRUE(ok) << ok.status().message();
        EXPECT_TRUE(world.gpio.level(SimLine::kEstop));
        auto bad = send_control_command(path, "fault gpio.estop sideways");
        ASSERT_FALSE(bad);
        EXPECT_EQ(bad.status().code(), drivers::StatusCode::kProtocol);
        EXPECT_NE(bad.status().message().find("gpio.estop"), std::string::npos);
        ASSERT_TRUE(send_control_command(path, "quit"));
    }
    EXPECT_TRUE(quit_called);
    EXPECT_FALSE(fs::exists(path));  // the socket file goes with the server
    auto gone = send_control_command(path, "status");
    ASSERT_FALSE(gone);
    EXPECT_EQ(gone.status().code(), drivers::StatusCode::kNotFound);
    fs::remove_all(tmpl);
}

TEST(ControlServer, ServesManyClientsInARowAndAlongsideAnIdleOne) {
    World world(3);
    char tmpl[] = "/tmp/emask-ctl-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    const std::string path = std::string(tmpl) + "/ctl.sock";
    {
        auto server = ControlServer::start(world, path, {});
        ASSERT_TRUE(server) << server.status().message();
        // A client that connects and says nothing must not block the others.
        drivers::UniqueFd idle(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
        sockaddr_un addr{};
        addr.sun_family = AF_UNIX;
        std::memcpy(addr.sun_path, path.data(), path.size());
        ASSERT_EQ(::connect(idle.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)), 0);
        // Every connection is a new client: each must be answered (a freshly
        // accepted one was once read before it was polled, and dropped).
        for (int i = 0; i < 60; ++i) {
            auto reply = send_control_command(path, "fault can.delay " + std::to_string(i));
            ASSERT_TRUE(reply) << "command " << i << ": " << reply.status().message();
            EXPECT_EQ(world.faults.can_delay_ms.load(), static_cast<std::uint32_t>(i));
        }
    }
    fs::remove_all(tmpl);
}

TEST(SimulationDoc, ListsEveryFaultOfTheCatalogue) {
    std::ifstream in(std::string(EMASK_SOURCE_DIR) + "/docs/simulation.md");
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string doc = ss.str();
    ASSERT_FALSE(doc.empty());
    for (const FaultInfo& f : fault_catalogue())
        EXPECT_NE(doc.find("| `" + std::string(f.name) + "` |"), std::string::npos) << f.name;
}

}  // namespace
}  // namespace emask::sim::app
