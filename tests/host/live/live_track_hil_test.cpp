// `emask track --live` end to end: a private emask-sim + emaskd (the
// whole-daemon harness, docs/firmware-tests.md), a small virtual head from
// emask-sim-head, the sim camera's map from emask-sim-map, and the real
// `emask` binary as a subprocess for a few seconds of 60 Hz tracking.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include <tiny_gltf.h>
#include <nlohmann/json.hpp>

#include "appliance.hpp"
#include "csv_table.hpp"

namespace emask::host::live {
namespace {

namespace fs = std::filesystem;
using firmware::daemon::testing::Appliance;

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

// Runs a command line with stdout/stderr to files in dir; the exit code.
int run(const std::string& command, const fs::path& dir, const std::string& name) {
    const std::string line =
        command + " >" + (dir / (name + ".out")).string() + " 2>" + (dir / (name + ".err")).string();
    const int rc = std::system(line.c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : 128;
}

class LiveTrackHil : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("emask-live-hil-" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
        ASSERT_EQ(run(std::string(EMASK_SIM_HEAD_BIN) + " --clean --columns 256 --rows 128 --out " +
                          (dir_ / "head.cyb").string() + " --texture " + (dir_ / "head.png").string(),
                      dir_, "head"),
                  0)
            << slurp(dir_ / "head.err");
        ASSERT_EQ(run(std::string(EMASK_SIM_MAP_BIN) + " --out " + (dir_ / "map.toml").string(), dir_, "map"),
                  0)
            << slurp(dir_ / "map.err");
    }
    void TearDown() override {
        if (!HasFailure()) fs::remove_all(dir_);
    }
    fs::path dir_;
};

TEST_F(LiveTrackHil, RecordsWarpsAndPullsAFiveSecondSession) {
    auto app = Appliance::start({});
    ASSERT_TRUE(app) << app.status().message();
    (*app)->client.reset();  // the CLI is the host now
    const std::string url = "hidsock:" + (*app)->sim.endpoint("hid");
    const fs::path out = dir_ / "live";
    const int rate_hz = 60;
    const double duration_s = 5;
    const int rc =
        run(std::string(EMASK_BIN) + " track --live --device " + url + " --model " +
                (dir_ / "head.cyb").string() + " --texture " + (dir_ / "head.png").string() + " --map " +
                (dir_ / "map.toml").string() + " --out " + out.string() +
                " --duration-s 5 --rate-hz 60 --exposure-us 2000 --auto 64 --spot-size-px 6 --json",
            dir_, "track");
    ASSERT_EQ(rc, 0) << slurp(dir_ / "track.err") << (*app)->diagnostics();

    const auto summary = nlohmann::json::parse(slurp(out / "live-summary.json"));
    EXPECT_EQ(summary, nlohmann::json::parse(slurp(dir_ / "track.out")));  // --json prints it
    const auto frames = summary["frames"].get<std::uint64_t>();
    // Every camera frame of the session is received or explained: a loaded
    // machine makes the simulator drop frames (device_dropped), never the
    // host silently.
    const auto accounted = frames + summary["frames_skipped"].get<std::uint64_t>();
    EXPECT_GE(accounted, static_cast<std::uint64_t>(0.85 * rate_hz * duration_s)) << summary.dump();
    EXPECT_LE(accounted, static_cast<std::uint64_t>(1.05 * rate_hz * duration_s) + 5) << summary.dump();
    EXPECT_GE(frames, static_cast<std::uint64_t>(0.25 * rate_hz * duration_s)) << summary.dump();
    EXPECT_GE(summary["rate_hz"].get<double>(), 0.95 * rate_hz);
    EXPECT_LE(summary["rate_hz"].get<double>(), 1.05 * rate_hz);
    // No gaps without a cause: the link was never cut and the device dropped nothing.
    const bool device_lost_none = summary["device_dropped"].get<std::uint64_t>() == 0 &&
                                  summary["undelivered"].get<std::uint64_t>() == 0;
    if (device_lost_none) {
        EXPECT_EQ(summary["frame_seq_gaps"].get<std::uint64_t>(), 0U) << summary.dump();
    }
    EXPECT_LE(summary["frames_skipped"].get<std::uint64_t>(),
              summary["device_dropped"].get<std::uint64_t>() + summary["undelivered"].get<std::uint64_t>());
    EXPECT_EQ(summary["frames_incomplete"], 0);
    EXPECT_TRUE(summary["session_complete"].get<bool>());
    EXPECT_GT(summary["session_id"].get<std::uint32_t>(), 0U);
    EXPECT_GE(summary["spots_max"].get<std::uint64_t>(), 4U);
    EXPECT_LE(summary["spots_max"].get<std::uint64_t>(), 64U);
    EXPECT_EQ(summary["device"], url);
    const auto& e2w = summary["latency"]["exposure_to_warped"];
    // Frames before the first one with spots (auto seeding) are not recorded: at most half a second.
    EXPECT_GE(e2w["samples"].get<std::uint64_t>() + rate_hz / 2, frames) << summary.dump();
    EXPECT_LE(e2w["samples"].get<std::uint64_t>(), frames);
    // Mid-exposure → warped on one clock: at least the exposure's second
    // half; below half a second (a sanity bound: a wrong clock or a stuck
    // pipeline is off by far more; the targets are measured by live_bench
    // and scripts/measure-live, not by a test, and a loaded 2-core machine
    // makes the simulator itself run ~100 ms behind).
    EXPECT_GT(e2w["p50_us"].get<double>(), 1000.0);
    EXPECT_LT(e2w["p99_us"].get<double>(), 500000.0) << summary.dump();
    EXPECT_GT(summary["latency"]["received_to_warped"]["p50_us"].get<double>(), 0.0);
    EXPECT_LT(summary["latency"]["received_to_warped"]["p99_us"].get<double>(), 20000.0);

    // latency.csv: every recorded frame once, increasing frame_seq; tracks.csv
    // has every one of them (stream frame = frame_seq − the first).
    auto latency = firmware::daemon::testing::parse_csv(slurp(out / "latency.csv"));
    ASSERT_TRUE(latency) << latency.status().message();
    ASSERT_EQ(latency->header,
              (std::vector<std::string>{"frame_seq", "mid_exposure_us", "received_us", "warped_us"}));
    ASSERT_GE(latency->rows.size(), 10U);
    EXPECT_EQ(latency->rows.size(), e2w["samples"].get<std::uint64_t>());
    auto tracks = firmware::daemon::testing::parse_csv(slurp(out / "tracks.csv"));
    ASSERT_TRUE(tracks) << tracks.status().message();
    std::set<long> track_frames;
    for (const auto& r : tracks->rows) track_frames.insert(std::stol(r[0]));
    const long first_seq = std::stol(latency->rows.front()[0]);
    long previous = -1;
    for (const auto& r : latency->rows) {
        const long seq = std::stol(r[0]);
        EXPECT_GT(seq, previous);
        previous = seq;
        EXPECT_TRUE(track_frames.count(seq - first_seq)) << "frame_seq " << seq << " missing from tracks.csv";
        const long mid = std::stol(r[1]), received = std::stol(r[2]), warped = std::stol(r[3]);
        EXPECT_LE(mid, received);
        EXPECT_LE(received, warped);
    }
    EXPECT_EQ(track_frames.size(), latency->rows.size());

    // The device's own session, pulled and complete; its tracks hold at least ours.
    EXPECT_TRUE(fs::exists(out / "session" / "metadata.json"));
    EXPECT_TRUE(fs::exists(out / "session" / "tracks.csv"));
    EXPECT_TRUE(fs::exists(out / "map-resolved.toml"));

    // warp.glb parses and holds an animation.
    tinygltf::Model model;
    tinygltf::TinyGLTF loader;
    std::string err, warn;
    ASSERT_TRUE(loader.LoadBinaryFromFile(&model, &err, &warn, (out / "warp.glb").string())) << err;
    EXPECT_EQ(model.meshes.size(), 1U);
    EXPECT_GE(model.animations.size(), 1U);
}

TEST_F(LiveTrackHil, RefusesWhenTheApplianceIsNotIdleAndNamesBadFlags) {
    const fs::path out = dir_ / "bad";
    // Bad arguments: exit 2 naming the flag, before any device is looked for.
    EXPECT_EQ(run(std::string(EMASK_BIN) + " track --live --device hidsock:/nonexistent --map m.toml --out " +
                      out.string(),
                  dir_, "nomodel"),
              2);
    EXPECT_NE(slurp(dir_ / "nomodel.err").find("--model"), std::string::npos) << slurp(dir_ / "nomodel.err");
    EXPECT_EQ(run(std::string(EMASK_BIN) + " track --live --device hidsock:/nonexistent --model " +
                      (dir_ / "head.cyb").string() + " --map " + (dir_ / "map.toml").string() + " --out " +
                      out.string() + " --rate-hz 0",
                  dir_, "rate"),
              2);
    EXPECT_NE(slurp(dir_ / "rate.err").find("--rate-hz"), std::string::npos) << slurp(dir_ / "rate.err");
    // No appliance there: exit 1.
    EXPECT_EQ(run(std::string(EMASK_BIN) + " track --live --device hidsock:" + (dir_ / "none.sock").string() +
                      " --connect-timeout-ms 300 --model " + (dir_ / "head.cyb").string() + " --texture " +
                      (dir_ / "head.png").string() + " --map " + (dir_ / "map.toml").string() + " --out " +
                      out.string(),
                  dir_, "absent"),
              1)
        << slurp(dir_ / "absent.err");

    // Tracking already: refused (exit 3).
    auto app = Appliance::start({});
    ASSERT_TRUE(app) << app.status().message();
    namespace ph = protocol::hid;
    ph::StartTracking t;
    t.frame_rate_hz = 30;
    t.exposure_us = 2000;
    t.spot_size_q4_px = 96;
    t.max_spots = 16;
    auto r = (*app)->client->command(t);
    ASSERT_TRUE(r) << r.status().message();
    ASSERT_EQ(r->result, ph::ResultCode::kOk);
    (*app)->client.reset();
    const std::string url = "hidsock:" + (*app)->sim.endpoint("hid");
    EXPECT_EQ(run(std::string(EMASK_BIN) + " track --live --device " + url + " --model " +
                      (dir_ / "head.cyb").string() + " --texture " + (dir_ / "head.png").string() +
                      " --map " + (dir_ / "map.toml").string() + " --out " + out.string(),
                  dir_, "busy"),
              3)
        << slurp(dir_ / "busy.err");
    EXPECT_NE(slurp(dir_ / "busy.err").find("not idle"), std::string::npos) << slurp(dir_ / "busy.err");
}

}  // namespace
}  // namespace emask::host::live
