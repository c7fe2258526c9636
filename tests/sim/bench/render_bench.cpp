// Scene renderer speed (docs/sim/render.md, "Speed"): each frame size with its
// baseline in the same run: BM_SensorOnly is the noise + quantisation pass
// alone over the same frame, so the rasterizer's share is the difference.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <vector>

#include "emask/sim/render.hpp"
#include "sensor.hpp"

namespace {

using emask::sim::CameraModel;
using emask::sim::RenderFormat;
using emask::sim::RenderInput;
using emask::sim::SceneKind;

CameraModel camera_for(std::uint32_t width, std::uint32_t height) {
    CameraModel camera;
    camera.width_px = width;
    camera.height_px = height;
    camera.focal_px = 800.0 * width / 640.0;  // the same field of view at every size
    camera.cx_px = (width - 1) / 2.0;
    camera.cy_px = (height - 1) / 2.0;
    camera.distance_mm = 1000.0;
    return camera;
}

void render_frames(benchmark::State& state, SceneKind scene, RenderFormat format) {
    const auto camera =
        camera_for(static_cast<std::uint32_t>(state.range(0)), static_cast<std::uint32_t>(state.range(1)));
    auto renderer = emask::sim::make_renderer(camera, {EMASK_SIM_DATA_DIR, ""});
    if (!renderer) {
        state.SkipWithError(renderer.status().message().c_str());
        return;
    }
    const std::size_t channels = format == RenderFormat::kRgb888 ? 3 : 1;
    std::vector<std::uint8_t> pixels(std::size_t{camera.width_px} * camera.height_px * channels);
    emask::sim::FrameTruth truth;
    truth.dots.reserve(256);
    RenderInput input;
    input.scene = scene;
    input.format = format;
    input.exposure_us = scene == SceneKind::kScan ? 4000 : 1000;
    input.photo_light = scene == SceneKind::kScan ? 1.0 : 0.0;
    input.line_light = scene == SceneKind::kScan ? 1.0 : 0.0;
    input.coax_light = scene == SceneKind::kTracking ? 1.0 : 0.0;
    std::uint64_t frame = 0;
    for (auto _ : state) {
        input.noise_seed = frame;
        input.turntable_angle_rad = 0.01 * static_cast<double>(frame);
        input.performance_time_s = static_cast<double>(frame) / 120.0;
        renderer->get()->render(input, pixels.data(), camera.width_px * channels, &truth);
        benchmark::DoNotOptimize(pixels.data());
        ++frame;
    }
    state.counters["fps"] =
        benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_Tracking(benchmark::State& state) {
    render_frames(state, SceneKind::kTracking, RenderFormat::kMono8);
}
void BM_ScanMono(benchmark::State& state) { render_frames(state, SceneKind::kScan, RenderFormat::kMono8); }
void BM_ScanRgb(benchmark::State& state) { render_frames(state, SceneKind::kScan, RenderFormat::kRgb888); }

// Baseline: the sensor pass alone (shot + read noise, gain, quantisation) over
// a flat field of the same size.
void BM_SensorOnly(benchmark::State& state) {
    const auto width = static_cast<std::size_t>(state.range(0));
    const auto height = static_cast<std::size_t>(state.range(1));
    const auto channels = static_cast<std::size_t>(state.range(2));
    const emask::sim::render::Sensor sensor({});
    emask::sim::render::Xoshiro256 rng(1);
    std::vector<float> electrons(width * height * channels, 3000.0F);
    std::vector<std::uint8_t> pixels(width * height * channels);
    for (auto _ : state) {
        for (std::size_t y = 0; y < height; ++y) {
            sensor.expose_row(electrons.data() + y * width * channels, nullptr, width * channels, channels,
                              1.0F, rng, pixels.data() + y * width * channels);
        }
        benchmark::DoNotOptimize(pixels.data());
    }
    state.counters["fps"] =
        benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// Baseline: clearing a frame of the same size.
void BM_Memset(benchmark::State& state) {
    std::vector<std::uint8_t> pixels(
        static_cast<std::size_t>(state.range(0) * state.range(1) * state.range(2)));
    for (auto _ : state) {
        std::fill(pixels.begin(), pixels.end(), std::uint8_t{0});
        benchmark::DoNotOptimize(pixels.data());
    }
    state.counters["fps"] =
        benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK(BM_Memset)
    ->Args({640, 480, 1})
    ->Args({1456, 1088, 1})
    ->Args({1456, 1088, 3})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SensorOnly)
    ->Args({640, 480, 1})
    ->Args({1456, 1088, 1})
    ->Args({1456, 1088, 3})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Tracking)->Args({640, 480})->Args({1456, 1088})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ScanMono)->Args({640, 480})->Args({1456, 1088})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ScanRgb)->Args({1456, 1088})->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
