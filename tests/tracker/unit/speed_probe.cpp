// A development tool (not a test): rough per-frame timings of track() and
// detect_and_seed() on a 1456x1088 frame. The real figures come from the
// Google Benchmark suite in tests/bench/.
//   tracker_speed_probe [spots] [bits]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "emask/test_support/random.hpp"
#include "emask/test_support/scene.hpp"
#include "emask/tracker/tracker.hpp"

namespace ts = emask::test_support;
namespace tr = emask::tracker;

namespace {

template <typename View, typename Pixel>
void run(const std::vector<ts::Frame>& frames, int spots, int treps_arg) {
    const ts::Frame& fr = frames[0];
    auto view_of = [](const ts::Frame& f) {
        if constexpr (sizeof(Pixel) == 1)
            return View(f.data8(), f.width_px, f.height_px, f.stride_bytes);
        else
            return View(f.data16(), f.width_px, f.height_px, f.stride_bytes);
    };
    const View view = view_of(fr);
    tr::TrackerConfig cfg;
    cfg.max_spots = static_cast<std::size_t>(spots);
    tr::Tracker tracker(cfg);
    tracker.reserve(fr.width_px, fr.height_px);
    using clock = std::chrono::steady_clock;
    const int reps = std::max(treps_arg / 20, 1);
    std::size_t found = 0;
    auto t0 = clock::now();
    for (int i = 0; i < reps; ++i) found = tracker.detect_and_seed(view);
    auto t1 = clock::now();
    const double detect_us = std::chrono::duration<double, std::micro>(t1 - t0).count() / reps;
    for (int i = 0; i < 16; ++i) tracker.track(view_of(frames[i % frames.size()]));
    const int treps = treps_arg;
    t0 = clock::now();
    std::size_t tracked = 0;
    double iterations = 0;
    for (int i = 0; i < treps; ++i) {
        const auto out = tracker.track(view_of(frames[i % frames.size()]));
        tracked = 0;
        for (const auto& s : out) {
            tracked += s.state != tr::SpotState::kLost;
            iterations += s.iterations;
        }
    }
    t1 = clock::now();
    const double track_us = std::chrono::duration<double, std::micro>(t1 - t0).count() / treps;
    const auto& st = tracker.detection_stats();
    std::printf(
        "spots=%d detected=%zu (components %zu) detect=%.1f us  tracked=%zu track=%.2f us/frame "
        "iterations/spot=%.2f\n",
        spots, found, st.components, detect_us, tracked, track_us, iterations / (treps * spots));
}

}  // namespace

int main(int argc, char** argv) {
    const int spots = argc > 1 ? std::atoi(argv[1]) : 64;
    const int bits = argc > 2 ? std::atoi(argv[2]) : 8;
    const int treps = argc > 3 ? std::atoi(argv[3]) : 4000;
    ts::Scene scene;
    scene.width_px = 1456;
    scene.height_px = 1088;
    scene.sensor.bits_per_pixel = bits;
    scene.sensor.saturation_dn = bits == 8 ? 255 : 4095;
    scene.background.level_dn = bits == 8 ? 10 : 100;
    ts::Random rng(7);
    const ts::SpotShape shape = ts::GaussianSpot{1.8};
    scene.spots = ts::grid_of_spots(spots, scene.width_px, scene.height_px, 40, shape,
                                    ts::flux_for_peak(shape, bits == 8 ? 180 : 2000), 2.0, rng);
    // Like the benchmark: periodic motion of 0.5 px amplitude over 8 frames.
    scene.frame_count = 8;
    for (auto& spot : scene.spots) {
        spot.trajectory.amplitude_x_px = 0.5;
        spot.trajectory.amplitude_y_px = 0.5;
        spot.trajectory.period_frames = 8;
        spot.trajectory.phase_x_rad = rng.uniform(0.0, 6.28);
        spot.trajectory.phase_y_rad = rng.uniform(0.0, 6.28);
    }
    const std::vector<ts::Frame> frames = ts::SceneRenderer(scene).render_all();
    if (bits == 8)
        run<tr::Gray8View, std::uint8_t>(frames, spots, treps);
    else
        run<tr::Gray16View, std::uint16_t>(frames, spots, treps);
    return 0;
}
