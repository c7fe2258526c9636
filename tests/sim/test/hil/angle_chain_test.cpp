// The angle chain end to end, through a running emask-sim: the firmware's
// Turntable master (simcan:) spins the virtual drive, the firmware's camera
// driver (simcam:) stamps each frame's mid-exposure, and the master's
// interpolated angle at that time must match the angle the world recorded
// for the same frame in its truth file (frames.jsonl). This is the number
// slit-scan depends on: every column is placed at that angle.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "emask/drivers/camera.hpp"
#include "emask/drivers/can_bus.hpp"
#include "emask/drivers/clock.hpp"
#include "emask/drivers/turntable.hpp"
#include "sim_process.hpp"

namespace emask::sim::testing {
namespace {

using drivers::MonotonicUs;
using drivers::TurntableActivity;
using drivers::TurntablePhase;
using drivers::TurntableStatus;

// Every truth line for the sequence numbers in `wanted`, waiting at most
// `limit_ms` for the writer thread to write them (it flushes whenever its
// queue is empty, so a reader sees whole lines).
std::map<std::uint64_t, nlohmann::json> read_truth(const std::string& path,
                                                   const std::vector<std::uint64_t>& wanted, int limit_ms) {
    std::map<std::uint64_t, nlohmann::json> out;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(limit_ms);
    for (;;) {
        out.clear();
        std::ifstream in(path);
        std::string line;
        while (std::getline(in, line)) {
            auto j = nlohmann::json::parse(line, nullptr, false);
            if (j.is_discarded() || !j.contains("seq")) continue;
            const auto seq =
                j["seq"].get<std::uint64_t>();  // before the move: json's operator= takes by value
            out[seq] = std::move(j);
        }
        const bool all =
            std::all_of(wanted.begin(), wanted.end(), [&](std::uint64_t s) { return out.count(s); });
        if (all || std::chrono::steady_clock::now() > deadline) return out;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
}

struct CapturedFrame {
    std::uint64_t sequence = 0;
    MonotonicUs mid_exposure_us = 0;
};

TEST(WorldHil, AngleChainFirmwareAngleAtMidExposureMatchesTruth) {
    auto sim = SimProcess::start(std::vector<std::string>{"--scene", "scan"});
    ASSERT_TRUE(sim) << sim.status().message();

    // The camera is configured before the table turns: configure() builds the
    // renderer in the simulator, and the master must be polled every SYNC.
    auto url = drivers::parse_device_url("simcam:" + sim->endpoint("camera"), "camera.device");
    ASSERT_TRUE(url) << url.status().message();
    auto cam = drivers::open_camera(*url, "camera.device");
    ASSERT_TRUE(cam) << cam.status().message();
    drivers::CameraConfig cfg;
    cfg.width_px = 320;  // the angle needs no pixels: keep the simulator's renderer light
    cfg.height_px = 240;
    cfg.format = drivers::PixelFormat::kMono8;
    cfg.frame_duration_us = 40'000;  // 25 fps: leaves the Debug renderer room on a loaded box
    cfg.exposure_us = 2'000;
    cfg.buffer_count = 4;
    ASSERT_TRUE((*cam)->validate(cfg));
    ASSERT_TRUE((*cam)->configure(cfg));
    auto bus = drivers::open_can_bus("simcan:" + sim->endpoint("can"), "can.bus");
    ASSERT_TRUE(bus) << bus.status().message();
    auto table = drivers::Turntable::create(**bus, drivers::TurntableConfig{});  // the firmware's defaults
    ASSERT_TRUE(table) << table.status().message();
    drivers::Turntable& tt = **table;
    ASSERT_TRUE(tt.start());
    auto up = tt.run_until([](const TurntableStatus& s) { return s.phase == TurntablePhase::kRunning; },
                           5'000'000, "bring-up");
    ASSERT_TRUE(up) << up.message();
    ASSERT_TRUE(tt.enable());
    auto en = tt.run_until(
        [](const TurntableStatus& s) { return s.enabled && s.activity == TurntableActivity::kIdle; },
        3'000'000, "enable");
    ASSERT_TRUE(en) << en.message();
    ASSERT_TRUE(tt.spin(36.0));
    // 36 deg/s at the default 30 deg/s^2 takes 1.2 s.
    auto at_speed = tt.run_until(
        [](const TurntableStatus& s) {
            return s.activity == TurntableActivity::kSpinning && std::fabs(s.velocity_deg_per_s - 36.0) < 1.0;
        },
        4'000'000, "36 deg/s");
    ASSERT_TRUE(at_speed) << at_speed.message();

    ASSERT_TRUE((*cam)->start());

    // One thread owns both objects, as the firmware's poll loop does: the
    // master is polled (SYNC every 10 ms) and frames are taken without
    // waiting. Angles are asked for afterwards, when samples on both sides
    // of every mid-exposure are in the history (40 s of it).
    std::vector<CapturedFrame> frames;
    std::uint64_t dropped = 0;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(4);
    while (frames.size() < 30 && std::chrono::steady_clock::now() < deadline) {
        (void)tt.poll(2'000);
        auto f = (*cam)->next_frame(std::chrono::milliseconds(0));
        if (!f) {
            ASSERT_EQ(f.status().code(), drivers::StatusCode::kTimeout) << f.status().message();
            continue;
        }
        dropped += f->meta().dropped_before;
        frames.push_back({f->meta().sequence, f->meta().mid_exposure_us});
    }
    ASSERT_GE(frames.size(), 30U) << "frames lost on the way: " << dropped;
    const MonotonicUs settle_until = drivers::monotonic_now_us() + 60'000;
    while (drivers::monotonic_now_us() < settle_until) (void)tt.poll(2'000);
    ASSERT_FALSE(tt.status().faulted()) << tt.status().fault_text() << " at "
                                        << (static_cast<long long>(tt.status().fault_us) -
                                            static_cast<long long>(frames.front().mid_exposure_us)) /
                                               1000
                                        << " ms from the first frame; frames " << frames.size()
                                        << ", late samples " << tt.status().late_samples;
    ASSERT_TRUE((*cam)->stop());

    std::vector<std::uint64_t> seqs;
    for (const auto& f : frames) seqs.push_back(f.sequence);
    const auto truth = read_truth(sim->endpoint("camera_truth"), seqs, 2000);

    std::map<std::string, int> fates;  // of every slot in the run, for the report
    for (const auto& [seq, line] : truth)
        if (seq <= frames.back().sequence) ++fates[line["fate"].get<std::string>()];
    std::string fate_text;
    for (const auto& [fate, n] : fates) fate_text += " " + fate + " " + std::to_string(n);

    double err_min = 1e9, err_max = -1e9, err_sum = 0;
    for (const auto& f : frames) {
        const auto it = truth.find(f.sequence);
        ASSERT_NE(it, truth.end()) << "no truth line for frame " << f.sequence;
        const nlohmann::json& t = it->second;
        ASSERT_TRUE(t.contains("angle_deg") && t["angle_deg"].is_number()) << t.dump();
        EXPECT_EQ(t["fate"], "delivered");
        // No jitter fault: the driver's mid-exposure is the world's, exactly.
        EXPECT_EQ(t["mid_exposure_us"].get<MonotonicUs>(), f.mid_exposure_us) << "frame " << f.sequence;
        const drivers::AngleAt a = tt.angle_at(f.mid_exposure_us);
        ASSERT_TRUE(a.ok()) << "frame " << f.sequence << ": " << drivers::to_string(a.error);
        EXPECT_FALSE(a.extrapolated) << "frame " << f.sequence;
        const double err = a.angle_deg - t["angle_deg"].get<double>();
        err_min = std::min(err_min, err);
        err_max = std::max(err_max, err);
        err_sum += err;
    }
    // The budget: linear interpolation between 10 ms samples of a table with
    // 1 % ripple and stutter (< 0.005 deg at 36 deg/s), 1-count encoder
    // quantisation (0.0003 deg), and the SYNC's bus timestamp vs. when the
    // drive sampled (the same hub time: 0). 0.05 deg is 1.4 ms of table
    // travel: anything beyond means a clock or a timestamp is wrong.
    EXPECT_GT(err_min, -0.05) << "max " << err_max;
    EXPECT_LT(err_max, 0.05) << "min " << err_min;

    // The angles move at the commanded speed (both the firmware's and the
    // truth's), so the match above is not two frozen numbers agreeing.
    const auto& first = frames.front();
    const auto& last = frames.back();
    const double dt_s = static_cast<double>(last.mid_exposure_us - first.mid_exposure_us) / 1e6;
    ASSERT_GT(dt_s, 0.9);  // 30 frames at 25 fps, plus any drops
    const double fw_rate =
        (tt.angle_at(last.mid_exposure_us).angle_deg - tt.angle_at(first.mid_exposure_us).angle_deg) / dt_s;
    const double truth_rate = (truth.at(last.sequence)["angle_deg"].get<double>() -
                               truth.at(first.sequence)["angle_deg"].get<double>()) /
                              dt_s;
    // 1 % ripple; a stutter (30 % for 80 ms, 0.2/s) costs at most ~0.9 deg/s over 1.2 s.
    EXPECT_GT(fw_rate, 34.5);
    EXPECT_LT(fw_rate, 36.6);
    EXPECT_GT(truth_rate, 34.5);
    EXPECT_LT(truth_rate, 36.6);
    std::printf(
        "angle error at mid-exposure over %zu frames: min %+.5f deg, max %+.5f deg, mean %+.5f deg; "
        "rate firmware %.3f deg/s, truth %.3f deg/s; slots:%s\n",
        frames.size(), err_min, err_max, err_sum / static_cast<double>(frames.size()), fw_rate, truth_rate,
        fate_text.c_str());
}

}  // namespace
}  // namespace emask::sim::testing
