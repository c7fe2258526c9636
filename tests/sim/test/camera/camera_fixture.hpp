// Shared set-up for the virtual camera tests: a world with a turning table,
// a VirtualCamera on a socket in a fresh temp folder, and a reader for the
// truth file.
#pragma once

#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "emask/drivers/camera.hpp"
#include "emask/sim/virtual_camera.hpp"
#include "test_renderer.hpp"

namespace emask::sim::testing {

// One frames.jsonl line, the fields the tests look at.
struct TruthLine {
    std::uint64_t seq = 0;
    std::string fate;
    std::uint64_t mid_exposure_us = 0;
    std::uint64_t reported_mid_exposure_us = 0;
    std::uint64_t start_us = 0;
    std::uint64_t ready_us = 0;
    std::uint64_t sent_us = 0;
    std::uint32_t exposure_us = 0;
    double gain = 0;
    double angle_rad = 0;
    double angle_deg = 0;
    std::string scene;
    std::uint32_t dots_total = 0;
    double dot0_x = 0;
    bool dot2_visible = true;
};

inline std::string json_raw(const std::string& line, const std::string& key) {
    const std::string k = "\"" + key + "\":";
    const std::size_t at = line.find(k);
    if (at == std::string::npos) return {};
    std::size_t from = at + k.size();
    std::size_t to = line.find_first_of(",}]", from);
    std::string v = line.substr(from, to - from);
    if (!v.empty() && v.front() == '"') v = v.substr(1, v.size() - 2);
    return v;
}

inline std::map<std::uint64_t, TruthLine> read_truth(const std::string& path) {
    std::map<std::uint64_t, TruthLine> out;
    std::ifstream in(path);
    std::string line;
    while (std::getline(in, line)) {
        TruthLine t;
        t.seq = std::stoull(json_raw(line, "seq"));
        t.fate = json_raw(line, "fate");
        t.mid_exposure_us = std::stoull(json_raw(line, "mid_exposure_us"));
        t.reported_mid_exposure_us = std::stoull(json_raw(line, "reported_mid_exposure_us"));
        t.start_us = std::stoull(json_raw(line, "start_us"));
        t.ready_us = std::stoull(json_raw(line, "ready_us"));
        t.sent_us = std::stoull(json_raw(line, "sent_us"));
        t.exposure_us = static_cast<std::uint32_t>(std::stoul(json_raw(line, "exposure_us")));
        t.gain = std::stod(json_raw(line, "gain"));
        t.angle_rad = std::stod(json_raw(line, "angle_rad"));
        t.angle_deg = std::stod(json_raw(line, "angle_deg"));
        t.scene = json_raw(line, "scene");
        t.dots_total = static_cast<std::uint32_t>(std::stoul(json_raw(line, "dots_total")));
        if (t.dots_total == 3) {
            const std::size_t d0 = line.find("{\"id\":0");
            t.dot0_x = std::stod(json_raw(line.substr(d0), "x"));
            const std::size_t d2 = line.find("{\"id\":2");
            t.dot2_visible = json_raw(line.substr(d2), "visible") == "true";
        }
        out[t.seq] = t;
    }
    return out;
}

class VirtualCameraTest : public ::testing::Test {
protected:
    static constexpr double kAngle0Rad = 0.5;
    static constexpr double kVelocityRadPerS = 2.0;

    void SetUp() override {
        std::string tmpl = std::filesystem::temp_directory_path() / "emask-simcam-XXXXXX";
        ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
        dir_ = tmpl;
        t_pub_us_ = drivers::monotonic_now_us();
        // One sample: every later angle is extrapolated with its velocity.
        world_.turntable.publish(TurntableSample{t_pub_us_, kAngle0Rad, kVelocityRadPerS});
        options_.socket_path = dir_ + "/camera.sock";
        options_.truth_dir = dir_ + "/truth";
        options_.make_renderer = make_test_renderer;
    }
    void TearDown() override {
        camera_.reset();
        sim_.reset();
        std::error_code ec;
        std::filesystem::remove_all(dir_, ec);
    }

    void start_sim() {
        auto sim = VirtualCamera::start(world_, options_);
        ASSERT_TRUE(sim) << sim.status().message();
        sim_ = std::move(*sim);
    }

    void open() {
        auto url = drivers::parse_device_url("simcam:" + options_.socket_path, "camera.device");
        ASSERT_TRUE(url);
        auto cam = drivers::open_camera(*url, "camera.device");
        ASSERT_TRUE(cam) << cam.status().message();
        camera_ = std::move(*cam);
    }

    static drivers::CameraConfig small_config() {
        drivers::CameraConfig c;
        c.width_px = 320;
        c.height_px = 240;
        c.format = drivers::PixelFormat::kMono8;
        c.frame_duration_us = 10'000;
        c.exposure_us = 4000;
        c.analogue_gain = 2.0F;
        c.buffer_count = 4;
        return c;
    }

    // Start, validate, configure and start streaming `config`.
    void stream(drivers::CameraConfig config = small_config()) {
        ASSERT_NO_FATAL_FAILURE(start_sim());
        ASSERT_NO_FATAL_FAILURE(open());
        auto v = camera_->validate(config);
        ASSERT_TRUE(v) << v.status().message();
        ASSERT_TRUE(camera_->configure(config).is_ok());
        drivers::Status s = camera_->start();
        ASSERT_TRUE(s.is_ok()) << s.message();
    }

    drivers::Frame next(int timeout_ms = 1000) {
        auto f = camera_->next_frame(std::chrono::milliseconds(timeout_ms));
        EXPECT_TRUE(f) << f.status().message();
        if (!f) return drivers::Frame{};
        return std::move(*f);
    }

    std::map<std::uint64_t, TruthLine> truth() {
        EXPECT_TRUE(sim_->flush_truth(2000));
        return read_truth(options_.truth_dir + "/frames.jsonl");
    }

    double expected_angle(std::uint64_t t_us) const {
        return kAngle0Rad + kVelocityRadPerS * static_cast<double>(t_us - t_pub_us_) / 1e6;
    }

    std::string dir_;
    World world_{1234};
    drivers::MonotonicUs t_pub_us_ = 0;
    VirtualCameraOptions options_;
    std::unique_ptr<VirtualCamera> sim_;
    std::unique_ptr<drivers::Camera> camera_;
};

}  // namespace emask::sim::testing
