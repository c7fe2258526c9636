// `emask view` argument errors (exit 2, one line naming the flag), and the
// no-display error, which must not crash or hang.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "../warp/synthetic_model.hpp"
#include "modelio/model_io.hpp"

namespace emask::host::view {
namespace {

namespace fs = std::filesystem;

struct CliRun {
    int status = -1;
    std::string output;
};

// Runs with no display and no re-exec under xvfb-run.
CliRun run(const std::string& args) {
    const std::string cmd =
        "env -u DISPLAY EMASK_VIEW_UNDER_XVFB=1 " + std::string(EMASK_BIN) + " view " + args + " 2>&1";
    FILE* p = popen(cmd.c_str(), "r");
    CliRun r;
    char buf[512];
    while (p && fgets(buf, sizeof buf, p)) r.output += buf;
    const int rc = p ? pclose(p) : -1;
    r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
    return r;
}

class ViewCli : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("emask_view_cli_" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
        model::HeadModel m = warp::test::synthetic_model(16, 32, false);
        ASSERT_FALSE(model::save_model(m, (dir_ / "model").string() + "/").has_value());
        std::ofstream(dir_ / "tracks.csv") << "frame,id,x,y,state\n0,1,10,10,tracked\n1,1,11,10,tracked\n";
        std::ofstream(dir_ / "map.toml")
            << "[defaults]\nradius_mm = 10\n[[spot]]\nid = 1\ntheta_deg = 0\ny_mm = 80\n";
    }
    void TearDown() override { fs::remove_all(dir_); }
    std::string common() const {
        return "--model " + (dir_ / "model").string() + " --map " + (dir_ / "map.toml").string();
    }
    fs::path dir_;
};

TEST_F(ViewCli, UsageErrorsNameTheFlag) {
    CliRun r = run(common());
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find("emask view: give --tracks FILE"), std::string::npos) << r.output;
    r = run("--map x.toml --tracks t.csv");
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.output.find("--model is required"), std::string::npos) << r.output;
    r = run(common() + " --tracks t.csv --live");
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.output.find("either --live or --tracks"), std::string::npos) << r.output;
    r = run(common() + " --tracks " + (dir_ / "tracks.csv").string() + " --size 10x10");
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.output.find("--size must be WxH"), std::string::npos) << r.output;
    r = run(common() + " --tracks " + (dir_ / "tracks.csv").string() + " --after-frames 3");
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.output.find("--after-frames needs --screenshot"), std::string::npos) << r.output;
    r = run(common() + " --tracks " + (dir_ / "tracks.csv").string() + " --fps 0");
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.output.find("--fps: expected a number > 0"), std::string::npos) << r.output;
    r = run(common() + " --tracks " + (dir_ / "tracks.csv").string() + " --camera-size 0x5");
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.output.find("--camera-size"), std::string::npos) << r.output;
}

TEST_F(ViewCli, BadInputFilesAreNamed) {
    const CliRun r = run(common() + " --tracks " + (dir_ / "missing.csv").string());
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find("missing.csv"), std::string::npos) << r.output;
    std::ofstream(dir_ / "bad.csv") << "frame,id,x,y,state\n0,1,10,10,flying\n";
    const CliRun bad = run(common() + " --tracks " + (dir_ / "bad.csv").string());
    EXPECT_EQ(bad.status, 2) << bad.output;
    EXPECT_NE(bad.output.find("bad.csv"), std::string::npos) << bad.output;
}

TEST_F(ViewCli, NoDisplayIsAClearErrorNotACrash) {
    const fs::path shot = dir_ / "shot.png";
    for (const std::string& extra : {std::string(), " --screenshot " + shot.string() + " --after-frames 2"}) {
        const CliRun r = run(common() + " --tracks " + (dir_ / "tracks.csv").string() + extra);
        EXPECT_EQ(r.status, 1) << r.output;
        EXPECT_NE(r.output.find("emask view: no display: set DISPLAY or run under xvfb-run"),
                  std::string::npos)
            << r.output;
    }
    EXPECT_FALSE(fs::exists(shot));
}

}  // namespace
}  // namespace emask::host::view
