// The device commands without an appliance: every usage error exits 2 naming
// the flag, a missing appliance exits 1 with the documented message, and the
// JSON outputs parse. No emask-sim or emaskd runs here.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "run_emask.hpp"

namespace emask::host::cli::testing {
namespace {

// Nothing to find: an empty simulator folder, no $EMASK_DEVICE.
class DeviceCliTest : public ::testing::Test {
protected:
    void SetUp() override {
        sim_dir_ = make_temp_dir("nosim");
        env_.vars["EMASK_SIM_DIR"] = sim_dir_;
        env_.vars["EMASK_DEVICE"] = std::nullopt;
    }
    void TearDown() override {
        std::error_code ec;
        std::filesystem::remove_all(sim_dir_, ec);
    }
    EmaskResult run(const std::vector<std::string>& args) { return run_emask(args, env_); }

    std::string sim_dir_;
    EmaskEnv env_;
};

struct UsageCase {
    std::vector<std::string> args;
    std::string named;  // what the one-line message must name
};

TEST_F(DeviceCliTest, UsageErrorsExitTwoNamingTheFlag) {
    const std::string out = sim_dir_ + "/out";
    const std::vector<UsageCase> cases = {
        {{"scan"}, "--out"},
        {{"scan", "--out", out, "--columns", "0"}, "--columns"},
        {{"scan", "--out", out, "--columns", "65536"}, "--columns"},
        {{"scan", "--out", out, "--columns", "12x"}, "--columns"},
        {{"scan", "--out", out, "--speed", "-1"}, "--speed"},
        {{"scan", "--out", out, "--speed", "fast"}, "--speed"},
        {{"scan", "--out", out, "--timeout-s", "0"}, "--timeout-s"},
        {{"scan", "--out", "/proc/emask-cannot-create"}, "--out"},
        {{"status", "--connect-timeout-ms", "soon"}, "--connect-timeout-ms"},
        {{"status", "--bogus"}, "--bogus"},
        {{"status", "extra"}, "extra"},
        {{"status", "--device", "hidsock:/x", "--serial", "S1"}, "--serial"},
        {{"status", "--device", "bogus:thing", "--connect-timeout-ms", "200"}, "bogus:thing"},
        {{"devices", "--jsno"}, "--jsno"},
        {{"sessions"}, "list | pull | delete"},
        {{"sessions", "lst"}, "lst"},
        {{"sessions", "pull", "--out", out}, "--all"},
        {{"sessions", "pull", "3", "--all", "--out", out}, "--all"},
        {{"sessions", "pull", "3"}, "--out"},
        {{"sessions", "pull", "abc", "--out", out}, "session ID"},
        {{"sessions", "pull", "0", "--out", out}, "session ID"},
        {{"sessions", "delete"}, "session ID"},
        {{"sessions", "delete", "4294967296"}, "session ID"},
        {{"clear-fault", "--mask", "nosuch"}, "nosuch"},
        {{"clear-fault", "--mask", "0x1000"}, "--mask"},
        {{"clear-fault", "--mask", "estop", "--all"}, "--all"},
        {{"stop", "--timeout-s", "x"}, "--timeout-s"},
    };
    for (const UsageCase& c : cases) {
        std::string joined;
        for (const std::string& a : c.args) joined += " " + a;
        const EmaskResult r = run(c.args);
        EXPECT_EQ(r.exit_code, 2) << "emask" << joined << "\n" << r.err;
        EXPECT_NE(r.err.find(c.named), std::string::npos) << "emask" << joined << ": " << r.err;
        // One line, starting with the command's name.
        EXPECT_EQ(r.err.rfind("emask ", 0), 0U) << "emask" << joined << ": " << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "emask" << joined << ": " << r.err;
        EXPECT_TRUE(r.out.empty()) << "emask" << joined << ": " << r.out;
    }
}

TEST_F(DeviceCliTest, NoApplianceFoundExitsOneWithTheDocumentedMessage) {
    for (const std::vector<std::string>& args :
         std::vector<std::vector<std::string>>{{"status"},
                                               {"sessions", "list"},
                                               {"stop"},
                                               {"clear-fault"},
                                               {"scan", "--out", sim_dir_ + "/scan"}}) {
        const EmaskResult r = run(args);
        EXPECT_EQ(r.exit_code, 1) << args[0] << ": " << r.err;
        EXPECT_NE(r.err.find("no appliance found"), std::string::npos) << args[0] << ": " << r.err;
        EXPECT_NE(r.err.find(sim_dir_ + "/hid.sock"), std::string::npos) << args[0] << ": " << r.err;
    }
}

TEST_F(DeviceCliTest, DevicesWithNoneFoundSaysSoAndExitsZero) {
    const EmaskResult text = run({"devices"});
    EXPECT_EQ(text.exit_code, 0) << text.err;
    EXPECT_TRUE(text.out.empty()) << text.out;
    EXPECT_NE(text.err.find("no appliance found"), std::string::npos) << text.err;

    const EmaskResult json = run({"devices", "--json"});
    EXPECT_EQ(json.exit_code, 0) << json.err;
    const nlohmann::json parsed = nlohmann::json::parse(json.out, nullptr, false);
    ASSERT_FALSE(parsed.is_discarded()) << json.out;
    EXPECT_TRUE(parsed.is_array());
    EXPECT_TRUE(parsed.empty());
}

TEST_F(DeviceCliTest, AMissingSocketExitsOneNamingThePath) {
    const std::string path = "/nonexistent/emask-test/hid.sock";
    for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
             {"status", "--device", "hidsock:" + path, "--connect-timeout-ms", "300"},
             {"sessions", "list", "--device", "hidsock:" + path, "--connect-timeout-ms", "300"}}) {
        const EmaskResult r = run(args);
        EXPECT_EQ(r.exit_code, 1) << r.err;
        EXPECT_NE(r.err.find(path), std::string::npos) << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    }
}

TEST_F(DeviceCliTest, EmaskDeviceIsTheDefaultAppliance) {
    // $EMASK_DEVICE picks the appliance when no flag does: its path is the
    // one the error names.
    env_.vars["EMASK_DEVICE"] = "hidsock:/nonexistent/from-env.sock";
    const EmaskResult r = run({"status", "--connect-timeout-ms", "300"});
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_NE(r.err.find("/nonexistent/from-env.sock"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace emask::host::cli::testing
