// The world is repeatable: two emask-sim processes with the same --seed, the
// same light settings and a still turntable give the same pixels for the
// same frame sequence number, and another seed gives other noise.
//
// Why this can hold in the tracking scene although the world runs on the
// real clock (docs/sim/camera.md): the renderer is given the turntable angle
// at mid-exposure (still: 0 in both), the light energy of the exposure
// (continuous: the intensity exactly), performance_time_s = mid_k - t0 =
// k * D + E / 2 (a function of the sequence number only, since exposure
// slot k starts at t0 + k * D), and the noise seed splitmix64(seed-derived ^
// sequence). None of them depends on when the process started.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "emask/drivers/camera.hpp"
#include "emask/drivers/clock.hpp"
#include "emask/drivers/gpio.hpp"
#include "emask/drivers/light_controller.hpp"
#include "emask/drivers/modbus_link.hpp"
#include "sim_process.hpp"

namespace emask::sim::testing {
namespace {

namespace pm = protocol::modbus;
using drivers::GpioRole;
using drivers::LightChannel;

struct FrameDigest {
    std::uint64_t fnv1a = 0;  // of every pixel, row by row
    double mean_dn = 0;
};

// Captures the first `count` frames of a fresh simulator with `seed`, the
// photo and coax lights on (continuous) and LIGHT_ENABLE high from before
// the camera starts, so every captured frame sees the same light.
void capture(const std::string& seed, std::size_t count, std::map<std::uint64_t, FrameDigest>& out) {
    auto sim = SimProcess::start(std::vector<std::string>{"--seed", seed, "--scene", "tracking"});
    ASSERT_TRUE(sim) << sim.status().message();
    ASSERT_EQ(sim->endpoint("seed"), seed);

    drivers::GpioConfig gc;
    gc.consumer = "emaskd";
    drivers::GpioLineConfig estop, light;
    estop.line.name = "ESTOP";
    light.line.name = "LIGHT_ENABLE";
    light.initial_active = true;
    gc.set(GpioRole::kEstop, estop);
    gc.set(GpioRole::kLightEnable, light);
    auto gurl = drivers::parse_device_url("simgpio:" + sim->endpoint("gpio"), "gpio.chip");
    ASSERT_TRUE(gurl) << gurl.status().message();
    auto gpio = drivers::open_gpio(*gurl, gc, "gpio");  // held open: released outputs fall low
    ASSERT_TRUE(gpio) << gpio.status().message();

    drivers::LightControllerOptions lo;
    lo.manage_watchdog = false;
    auto link =
        drivers::open_modbus_link("rtu:" + sim->endpoint("modbus_rtu_link") + ":115200:8N1:1", "modbus.link");
    ASSERT_TRUE(link) << link.status().message();
    auto lc = drivers::LightController::start(std::move(*link), lo);
    ASSERT_TRUE(lc) << lc.status().message();
    pm::ChannelSettings on;
    on.enabled = true;
    on.intensity_permille = 600;
    ASSERT_TRUE((*lc)->set_channel(LightChannel::kPhoto, on));
    on.intensity_permille = 1000;
    ASSERT_TRUE((*lc)->set_channel(LightChannel::kCoax, on));

    auto url = drivers::parse_device_url("simcam:" + sim->endpoint("camera"), "camera.device");
    ASSERT_TRUE(url) << url.status().message();
    auto cam = drivers::open_camera(*url, "camera.device");
    ASSERT_TRUE(cam) << cam.status().message();
    drivers::CameraConfig cfg;
    cfg.width_px = 320;
    cfg.height_px = 240;
    cfg.format = drivers::PixelFormat::kMono8;
    cfg.frame_duration_us = 50'000;
    cfg.exposure_us = 2'000;
    ASSERT_TRUE((*cam)->validate(cfg));
    ASSERT_TRUE((*cam)->configure(cfg));
    ASSERT_TRUE((*cam)->start());
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(3);
    while (out.size() < count && std::chrono::steady_clock::now() < deadline) {
        auto f = (*cam)->next_frame(std::chrono::milliseconds(200));
        if (!f) {
            ASSERT_EQ(f.status().code(), drivers::StatusCode::kTimeout) << f.status().message();
            continue;
        }
        const auto luma = f->view().luma8();
        ASSERT_TRUE(luma.has_value());
        FrameDigest d;
        d.fnv1a = 14695981039346656037ULL;
        double sum = 0;
        for (std::uint32_t y = 0; y < luma->height_px; ++y)
            for (std::uint32_t x = 0; x < luma->width_px; ++x) {
                const std::uint8_t v = luma->at(x, y);
                d.fnv1a = (d.fnv1a ^ v) * 1099511628211ULL;
                sum += v;
            }
        d.mean_dn = sum / (static_cast<double>(luma->width_px) * luma->height_px);
        out[f->meta().sequence] = d;
    }
    ASSERT_EQ(out.size(), count);
    ASSERT_TRUE((*cam)->stop());
}

TEST(WorldHil, SameSeedSamePixelsOtherSeedOtherNoise) {
    std::map<std::uint64_t, FrameDigest> a, b, c;
    ASSERT_NO_FATAL_FAILURE(capture("5", 5, a));
    ASSERT_NO_FATAL_FAILURE(capture("5", 5, b));
    ASSERT_NO_FATAL_FAILURE(capture("6", 5, c));

    int same = 0, differ = 0;
    for (const auto& [seq, da] : a) {
        // Not a black frame: the head is lit, so the hash covers rendering.
        EXPECT_GT(da.mean_dn, 3.0) << "frame " << seq;
        EXPECT_LT(da.mean_dn, 200.0) << "frame " << seq;
        if (const auto it = b.find(seq); it != b.end()) {
            EXPECT_EQ(it->second.fnv1a, da.fnv1a) << "seed 5 twice, frame " << seq;
            EXPECT_EQ(it->second.mean_dn, da.mean_dn) << "seed 5 twice, frame " << seq;
            ++same;
        }
        if (const auto it = c.find(seq); it != c.end()) {
            EXPECT_NE(it->second.fnv1a, da.fnv1a) << "seeds 5 and 6, frame " << seq;
            // Only the noise differs: the mean stays within a fraction of a DN.
            EXPECT_NEAR(it->second.mean_dn, da.mean_dn, 0.5) << "seeds 5 and 6, frame " << seq;
            ++differ;
        }
    }
    EXPECT_GE(same, 3) << "too few common sequence numbers to compare";
    EXPECT_GE(differ, 3) << "too few common sequence numbers to compare";
    // Within one run, each frame has its own noise.
    ASSERT_GE(a.size(), 2U);
    EXPECT_NE(a.begin()->second.fnv1a, std::next(a.begin())->second.fnv1a);
    std::printf("seed 5 twice: %d frames identical; seed 6: %d frames differ; frame %llu mean %.2f DN\n",
                same, differ, static_cast<unsigned long long>(a.begin()->first), a.begin()->second.mean_dn);
}

}  // namespace
}  // namespace emask::sim::testing
