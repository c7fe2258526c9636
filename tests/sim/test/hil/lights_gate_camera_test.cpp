// Lights gate the camera, through a running emask-sim: the firmware's
// LightController (Modbus RTU over the simulator's pty) and Gpio (simgpio:)
// decide what the firmware's camera (simcam:) sees in the tracking scene.
// The retroreflective dots are lit only by the coaxial light, which shines
// only while its channel is on AND the LIGHT_ENABLE power line is high; in
// triggered-pulse strobe mode only while a STROBE pulse overlaps the
// exposure. Each frame is checked three ways: what the firmware did (with
// its own timestamps), what the world's truth file says was lit, and the
// pixels.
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
using drivers::MonotonicUs;

constexpr std::uint32_t kWidthPx = 640;
constexpr std::uint32_t kHeightPx = 480;
constexpr std::uint32_t kExposureUs = 2'000;
constexpr std::uint32_t kFrameUs = 80'000;  // 12.5 fps: room for the Debug renderer on a loaded box

// Bounds on the 8-bit pixels. Unlit, the tracking scene is read noise only
// (4 e- RMS = 0.1 DN) plus the skin's faint coax return (< 10 DN at 2 ms),
// and no light at all here: 40 DN is far above both. Lit, a dot collects
// 12 e-/us x 2000 us = 24 000 e-, well past the 10 000 e- full well: 255.
constexpr int kDarkMaxDn = 40;
constexpr int kLitMaxDn = 250;
constexpr int kDotLitDn = 128;  // a bright dot

struct FrameCopy {
    std::uint64_t sequence = 0;
    MonotonicUs start_us = 0;  // start of exposure, from the driver's mid-exposure
    std::uint32_t exposure_us = 0;
    std::vector<std::uint8_t> pixels;  // kWidthPx x kHeightPx, packed
    int max_dn = 0;
    double mean_dn = 0;
};

FrameCopy copy_frame(const drivers::Frame& f) {
    FrameCopy c;
    c.sequence = f.meta().sequence;
    c.exposure_us = f.meta().exposure_us;
    c.start_us = f.meta().mid_exposure_us - c.exposure_us / 2;
    const auto luma = f.view().luma8();
    c.pixels.resize(static_cast<std::size_t>(kWidthPx) * kHeightPx);
    double sum = 0;
    for (std::uint32_t y = 0; y < luma->height_px; ++y)
        for (std::uint32_t x = 0; x < luma->width_px; ++x) {
            const std::uint8_t v = luma->at(x, y);
            c.pixels[static_cast<std::size_t>(y) * kWidthPx + x] = v;
            c.max_dn = std::max<int>(c.max_dn, v);
            sum += v;
        }
    c.mean_dn = sum / static_cast<double>(c.pixels.size());
    return c;
}

std::map<std::uint64_t, nlohmann::json> read_truth(const std::string& path, std::uint64_t up_to_seq,
                                                   int limit_ms) {
    std::map<std::uint64_t, nlohmann::json> out;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(limit_ms);
    for (;;) {
        out.clear();
        std::ifstream in(path);
        std::string line;
        while (std::getline(in, line)) {
            auto j = nlohmann::json::parse(line, nullptr, false);
            if (j.is_discarded() || !j.contains("seq")) continue;
            const auto seq = j["seq"].get<std::uint64_t>();
            out[seq] = std::move(j);
        }
        if (out.count(up_to_seq) || std::chrono::steady_clock::now() > deadline) return out;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
}

class LightsGateCamera : public ::testing::Test {
protected:
    void SetUp() override {
        auto sim = SimProcess::start(std::vector<std::string>{"--scene", "tracking"});
        ASSERT_TRUE(sim) << sim.status().message();
        sim_ = std::make_unique<SimProcess>(std::move(*sim));

        auto url = drivers::parse_device_url("simcam:" + sim_->endpoint("camera"), "camera.device");
        ASSERT_TRUE(url) << url.status().message();
        auto cam = drivers::open_camera(*url, "camera.device");
        ASSERT_TRUE(cam) << cam.status().message();
        cam_ = std::move(*cam);
        drivers::CameraConfig cfg;
        cfg.width_px = kWidthPx;
        cfg.height_px = kHeightPx;
        cfg.format = drivers::PixelFormat::kMono8;
        cfg.frame_duration_us = kFrameUs;
        cfg.exposure_us = kExposureUs;
        cfg.buffer_count = 4;
        auto v = cam_->validate(cfg);
        ASSERT_TRUE(v) << v.status().message();
        ASSERT_TRUE(cam_->configure(cfg));
        readout_us_ = static_cast<std::uint32_t>(std::ceil(kHeightPx * 14.8));  // docs/sim/camera.md

        // The board's wiring (boards/sim/board.toml [gpio.lines]).
        drivers::GpioConfig gc;
        gc.consumer = "emaskd";
        const auto line = [](const char* name) {
            drivers::GpioLineConfig l;
            l.line.name = name;
            return l;
        };
        gc.set(GpioRole::kEstop, line("ESTOP"));
        gc.set(GpioRole::kStartButton, line("START_BUTTON"));
        gc.set(GpioRole::kStrobe, line("STROBE"));
        gc.set(GpioRole::kLightEnable, line("LIGHT_ENABLE"));
        gc.set(GpioRole::kProjectorEnable, line("PROJECTOR_ENABLE"));
        gc.set(GpioRole::kStatusLed, line("STATUS_LED"));
        auto gurl = drivers::parse_device_url("simgpio:" + sim_->endpoint("gpio"), "gpio.chip");
        ASSERT_TRUE(gurl) << gurl.status().message();
        auto gpio = drivers::open_gpio(*gurl, gc, "gpio");
        ASSERT_TRUE(gpio) << gpio.status().message();
        gpio_ = std::move(*gpio);

        drivers::LightControllerOptions lo;
        lo.manage_watchdog = false;  // a fresh controller's watchdog is off; the test runs briefly
        auto link = drivers::open_modbus_link("rtu:" + sim_->endpoint("modbus_rtu_link") + ":115200:8N1:1",
                                              "modbus.link");
        ASSERT_TRUE(link) << link.status().message();
        auto lc = drivers::LightController::start(std::move(*link), lo);
        ASSERT_TRUE(lc) << lc.status().message();
        light_ = std::move(*lc);
    }
    void TearDown() override {
        if (cam_) (void)cam_->stop();
    }

    // Frames whose exposure started after `after_us`, copied out.
    std::vector<FrameCopy> frames_after(MonotonicUs after_us, std::size_t count) {
        std::vector<FrameCopy> out;
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(3);
        while (out.size() < count && std::chrono::steady_clock::now() < deadline) {
            auto f = cam_->next_frame(std::chrono::milliseconds(200));
            if (!f) {
                EXPECT_EQ(f.status().code(), drivers::StatusCode::kTimeout) << f.status().message();
                continue;
            }
            if (f->meta().mid_exposure_us - f->meta().exposure_us / 2 <= after_us) continue;
            out.push_back(copy_frame(*f));
        }
        EXPECT_EQ(out.size(), count) << "frames did not come";
        return out;
    }

    // For the visible truth dots inside the image (2 px margin): how many
    // there are, how many are bright (true peak >= kDotLitDn), and how many
    // show in the pixels as the truth says: the brightest pixel within one
    // pixel of the true centre is within max(10 DN, 20 %) of the true peak
    // (noise and sub-pixel position). Oblique dots are genuinely dim.
    struct DotCheck {
        int inside = 0, bright = 0, matched = 0;
    };
    static DotCheck check_dots(const FrameCopy& f, const nlohmann::json& truth) {
        DotCheck c;
        for (const auto& d : truth["dots"]) {
            if (!d["visible"].get<bool>()) continue;
            const int x = static_cast<int>(std::lround(d["x"].get<double>()));
            const int y = static_cast<int>(std::lround(d["y"].get<double>()));
            if (x < 2 || y < 2 || x > static_cast<int>(kWidthPx) - 3 || y > static_cast<int>(kHeightPx) - 3)
                continue;
            ++c.inside;
            const double peak = std::min(255.0, d["peak"].get<double>());
            if (peak >= kDotLitDn) ++c.bright;
            int best = 0;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx)
                    best = std::max<int>(best, f.pixels[static_cast<std::size_t>(y + dy) * kWidthPx +
                                                        static_cast<std::size_t>(x + dx)]);
            if (std::fabs(best - peak) <= std::max(10.0, 0.2 * peak)) ++c.matched;
        }
        return c;
    }

    void expect_dark(const FrameCopy& f, const nlohmann::json& truth, const char* why) {
        EXPECT_EQ(truth["coax"].get<double>(), 0.0) << why << ", frame " << f.sequence;
        EXPECT_LT(f.max_dn, kDarkMaxDn) << why << ", frame " << f.sequence;
        EXPECT_GE(f.max_dn, 0);
        EXPECT_LT(f.mean_dn, 2.0) << why << ", frame " << f.sequence;
    }
    void expect_lit(const FrameCopy& f, const nlohmann::json& truth, double min_coax, const char* why) {
        EXPECT_GE(truth["coax"].get<double>(), min_coax) << why << ", frame " << f.sequence;
        EXPECT_LE(truth["coax"].get<double>(), 1.0) << why << ", frame " << f.sequence;
        EXPECT_GE(f.max_dn, kLitMaxDn) << why << ", frame " << f.sequence;
        const DotCheck c = check_dots(f, truth);
        EXPECT_GE(c.bright, 5) << why << ", frame " << f.sequence << ": too few bright dots in view to judge";
        // The 10 % allows a dot at the edge of an occluder, whose centre
        // pixel the skin may cover.
        EXPECT_GE(c.matched * 10, c.inside * 9) << why << ", frame " << f.sequence << ": " << c.matched
                                                << " of " << c.inside << " dots as the truth says";
    }
    nlohmann::json truth_of(const std::map<std::uint64_t, nlohmann::json>& truth, std::uint64_t seq) {
        const auto it = truth.find(seq);
        EXPECT_NE(it, truth.end()) << "no truth line for frame " << seq;
        return it == truth.end() ? nlohmann::json::object({{"coax", -1.0}, {"dots", nlohmann::json::array()}})
                                 : it->second;
    }

    std::unique_ptr<SimProcess> sim_;
    std::unique_ptr<drivers::Camera> cam_;
    std::unique_ptr<drivers::Gpio> gpio_;
    std::unique_ptr<drivers::LightController> light_;
    std::uint32_t readout_us_ = 0;
};

TEST_F(LightsGateCamera, CoaxAndLightEnableBothNeededForDots) {
    ASSERT_TRUE(cam_->start());

    // Coax channel off, power line on.
    ASSERT_TRUE(gpio_->set(GpioRole::kLightEnable, true));
    const MonotonicUs t_a = drivers::monotonic_now_us();
    const auto a = frames_after(t_a, 3);

    // Coax channel on (continuous, full), power line off.
    pm::ChannelSettings coax;
    coax.enabled = true;
    coax.intensity_permille = 1000;
    ASSERT_TRUE(gpio_->set(GpioRole::kLightEnable, false));
    ASSERT_TRUE(light_->set_channel(LightChannel::kCoax, coax));
    const MonotonicUs t_b = drivers::monotonic_now_us();
    const auto b = frames_after(t_b, 3);

    // Both: the dots appear.
    ASSERT_TRUE(gpio_->set(GpioRole::kLightEnable, true));
    const MonotonicUs t_c = drivers::monotonic_now_us();
    const auto c = frames_after(t_c, 3);

    // Power line low again: dark at once, whatever the controller thinks.
    ASSERT_TRUE(gpio_->set(GpioRole::kLightEnable, false));
    const MonotonicUs t_d = drivers::monotonic_now_us();
    const auto d = frames_after(t_d, 3);
    ASSERT_FALSE(d.empty());

    const auto truth = read_truth(sim_->endpoint("camera_truth"), d.back().sequence, 2000);
    for (const auto& f : a) expect_dark(f, truth_of(truth, f.sequence), "coax off, LIGHT_ENABLE high");
    for (const auto& f : b) expect_dark(f, truth_of(truth, f.sequence), "coax on, LIGHT_ENABLE low");
    for (const auto& f : c) expect_lit(f, truth_of(truth, f.sequence), 1.0, "coax on, LIGHT_ENABLE high");
    for (const auto& f : d) expect_dark(f, truth_of(truth, f.sequence), "coax on, LIGHT_ENABLE low again");
    if (!c.empty()) {
        const DotCheck dc = check_dots(c.front(), truth_of(truth, c.front().sequence));
        std::printf(
            "lit frame %llu: max %d DN, mean %.2f DN, %d visible dots in view (%d bright), %d as the "
            "truth says; dark frame max %d DN\n",
            static_cast<unsigned long long>(c.front().sequence), c.front().max_dn, c.front().mean_dn,
            dc.inside, dc.bright, dc.matched, a.empty() ? -1 : a.front().max_dn);
    }
}

TEST_F(LightsGateCamera, TriggeredPulseLightsOnlyTheExposureItOverlaps) {
    // A pulse of one frame period less the readout, started when frame k has
    // arrived (after its readout), covers all of exposure k+1 and ends before
    // exposure k+2 starts, as long as the firmware reacts within
    // D - E - R = 70.9 ms of the frame's readout. (The Debug simulator
    // renders a 640x480 tracking frame in ~30 ms, which the frame's arrival
    // includes: hence 80 ms frames.)
    const std::uint32_t width_us = kFrameUs - readout_us_;
    pm::ChannelSettings coax;
    coax.enabled = true;
    coax.intensity_permille = 1000;
    coax.strobe_mode = pm::StrobeMode::kTriggeredPulse;
    coax.strobe_width_us = width_us;
    ASSERT_TRUE(light_->set_channel(LightChannel::kCoax, coax));
    ASSERT_TRUE(gpio_->set(GpioRole::kLightEnable, true));
    ASSERT_TRUE(cam_->start());

    // No pulses: dark although the channel is on and powered.
    const auto quiet = frames_after(drivers::monotonic_now_us(), 3);

    // Pulse after every other frame. Each pulse's rising edge is somewhere in
    // [before, after] of the set() call (the simulator stamps it when it
    // applies it, before it replies).
    struct Pulse {
        MonotonicUs before_us, after_us;
    };
    std::vector<Pulse> pulses;
    std::vector<FrameCopy> frames;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(4);
    while (frames.size() < 12 && std::chrono::steady_clock::now() < deadline) {
        auto f = cam_->next_frame(std::chrono::milliseconds(200));
        if (!f) {
            ASSERT_EQ(f.status().code(), drivers::StatusCode::kTimeout) << f.status().message();
            continue;
        }
        if (frames.size() % 2 == 0) {
            const MonotonicUs before = drivers::monotonic_now_us();
            ASSERT_TRUE(gpio_->set(GpioRole::kStrobe, true));
            const MonotonicUs after = drivers::monotonic_now_us();
            ASSERT_TRUE(gpio_->set(GpioRole::kStrobe, false));  // the controller times the pulse itself
            pulses.push_back({before, after});
        }
        frames.push_back(copy_frame(*f));
    }
    ASSERT_EQ(frames.size(), 12U);
    // The frame after the last one, which the last pulse lights.
    const auto tail = frames_after(frames.back().start_us, 1);
    ASSERT_EQ(tail.size(), 1U);
    frames.push_back(tail.front());

    const auto truth = read_truth(sim_->endpoint("camera_truth"), frames.back().sequence, 2000);
    for (const auto& f : quiet) expect_dark(f, truth_of(truth, f.sequence), "pulse mode, no pulses");

    // Classify each frame from the firmware's own timestamps alone: certainly
    // lit (a pulse covers the whole exposure for every possible edge time),
    // certainly dark (no pulse can overlap it), or undecided (a late or
    // partial overlap; only the pixel/truth agreement below is judged).
    int certain_lit = 0, certain_dark = 0;
    for (const auto& f : frames) {
        const MonotonicUs s = f.start_us, e = f.start_us + f.exposure_us;
        bool covered = false, possible = false;
        for (const Pulse& p : pulses) {
            if (p.after_us <= s && p.before_us + width_us >= e) covered = true;
            if (p.before_us < e && p.after_us + width_us > s) possible = true;
        }
        const nlohmann::json t = truth_of(truth, f.sequence);
        if (covered) {
            ++certain_lit;
            expect_lit(f, t, 1.0, "a pulse covers the whole exposure");
        } else if (!possible) {
            ++certain_dark;
            expect_dark(f, t, "no pulse overlaps the exposure");
        }
        // Whatever the classification, the pixels agree with the world.
        if (t["coax"].get<double>() == 0.0) {
            EXPECT_LT(f.max_dn, kDarkMaxDn) << "frame " << f.sequence;
        }
    }
    // 6 pulses: about 6 frames lit and 6 dark; a late reaction on the loaded
    // box can make one undecided, not more.
    EXPECT_GE(certain_lit, 5);
    EXPECT_LE(certain_lit, 7);
    EXPECT_GE(certain_dark, 5);
    EXPECT_LE(certain_dark, 7);
    std::printf("pulse mode: %zu pulses, %d frames certainly lit, %d certainly dark, %zu frames\n",
                pulses.size(), certain_lit, certain_dark, frames.size());
}

}  // namespace
}  // namespace emask::sim::testing
