// Identity over time: no id swaps while spots move (some of them close
// together), and blinks: a hidden spot is lost on exactly its hidden frames,
// keeps its last position, and comes back under the same id.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <vector>

#include "accuracy_harness.hpp"

namespace emask::tracker::accuracy {
namespace {

namespace ts = emask::test_support;

ts::Scene reference_sensor_scene(int width, int height, int frames, std::uint64_t seed) {
    const Condition c = reference_condition();
    ts::Scene s;
    s.width_px = width;
    s.height_px = height;
    s.row_padding_px = c.row_padding_px;
    s.frame_count = frames;
    s.seed = seed;
    s.sensor.bits_per_pixel = c.bits_per_pixel;
    s.sensor.saturation_dn = c.saturation_dn;
    s.sensor.gain_e_per_dn = c.gain_e_per_dn;
    s.sensor.read_noise_e = c.read_noise_e;
    s.sensor.black_level_dn = c.black_level_dn;
    s.background = c.background;
    return s;
}

// 24 pairs of spots 12 px apart circling their common centre (0.6 px/frame)
// while the pair drifts back and forth, plus 8 fast spots (up to ~3 px/frame,
// accelerating) on their own. 60 frames.
ts::Scene moving_scene() {
    ts::Scene s = reference_sensor_scene(512, 512, 60, 4242);
    const ts::SpotShape shape = ts::GaussianSpot{1.8};
    const double flux = ts::flux_for_peak(shape, 1000.0);
    ts::Random rng(9);
    std::uint16_t id = 0;
    for (int row = 0; row < 4; ++row) {
        for (int col = 0; col < 6; ++col) {
            const double cx = 50.0 + 82.0 * col + rng.uniform(-0.5, 0.5);
            const double cy = 50.0 + 95.0 * row + rng.uniform(-0.5, 0.5);
            const double spin0 = rng.uniform(0.0, 2.0 * std::numbers::pi);
            const double drift_phase = rng.uniform(0.0, 2.0 * std::numbers::pi);
            for (int member = 0; member < 2; ++member) {
                ts::SpotSpec spot;
                spot.id = id++;
                spot.shape = shape;
                spot.flux_dn = flux;
                for (int f = 0; f < s.frame_count; ++f) {
                    const double spin = spin0 + 0.1 * f + member * std::numbers::pi;
                    const double drift = 6.0 * std::sin(2.0 * std::numbers::pi * f / 30.0 + drift_phase);
                    spot.trajectory.path.push_back(
                        {cx + drift + 6.0 * std::cos(spin), cy + 6.0 * std::sin(spin)});
                }
                s.spots.push_back(std::move(spot));
            }
        }
    }
    for (int k = 0; k < 8; ++k) {
        ts::SpotSpec spot;
        spot.id = id++;
        spot.shape = shape;
        spot.flux_dn = flux;
        spot.trajectory.start = {60.0 + 56.0 * k + rng.uniform(-0.5, 0.5), 450.0 + rng.uniform(-0.5, 0.5)};
        spot.trajectory.amplitude_x_px = 18.0;
        spot.trajectory.amplitude_y_px = 12.0;
        spot.trajectory.period_frames = 40.0;
        spot.trajectory.phase_x_rad = rng.uniform(0.0, 2.0 * std::numbers::pi);
        spot.trajectory.phase_y_rad = rng.uniform(0.0, 2.0 * std::numbers::pi);
        s.spots.push_back(std::move(spot));
    }
    return s;
}

TEST(TrackerAccuracySequence, NoIdSwapsWhileSpotsMove) {
    const ts::SceneRenderer renderer(moving_scene());
    Tracker tracker;
    tracker.reserve(renderer.scene().width_px, renderer.scene().height_px);
    std::size_t swaps = 0;
    std::size_t lost = 0;
    std::size_t far = 0;
    double worst = 0.0;
    for (int k = 0; k < renderer.scene().frame_count; ++k) {
        const ts::Frame f = renderer.render(k);
        if (k == 0) {
            ASSERT_EQ(tracker.set_seeds(seeds_from_truth(f.truth, 0.5, 0.5)), TrackerError::kNone);
        }
        const auto spots = track_frame(tracker, f);
        ASSERT_EQ(spots.size(), f.truth.size());
        for (std::size_t i = 0; i < spots.size(); ++i) {
            ASSERT_EQ(spots[i].id, f.truth[i].id) << "spot order must stay the seed order";
            if (spots[i].state == SpotState::kLost) {
                ++lost;
                ADD_FAILURE() << "frame " << k << ": id " << spots[i].id << " lost";
                continue;
            }
            // Nearest truth must be its own.
            std::size_t nearest = 0;
            double best = std::numeric_limits<double>::infinity();
            for (std::size_t j = 0; j < f.truth.size(); ++j) {
                const double d = std::hypot(spots[i].x_px - f.truth[j].x_px, spots[i].y_px - f.truth[j].y_px);
                if (d < best) {
                    best = d;
                    nearest = j;
                }
            }
            if (nearest != i) {
                ++swaps;
                ADD_FAILURE() << "frame " << k << ": id " << spots[i].id << " is nearest truth id "
                              << f.truth[nearest].id;
            }
            const double own = std::hypot(spots[i].x_px - f.truth[i].x_px, spots[i].y_px - f.truth[i].y_px);
            worst = std::max(worst, own);
            if (k > 0 && own > 0.5) {
                ++far;
                ADD_FAILURE() << "frame " << k << ": id " << spots[i].id << " is " << own << " px off";
            }
        }
    }
    report("moving.worst_error_px", worst);
    report("moving.swaps", static_cast<double>(swaps));
    report("moving.lost", static_cast<double>(lost));
    EXPECT_EQ(swaps, 0u);
    EXPECT_EQ(lost, 0u);
    EXPECT_EQ(far, 0u);
}

// No latency is allowed: a spot is lost on its first hidden frame and found on
// its first visible one (the tracker measures every spot in every frame).
TEST(TrackerAccuracySequence, BlinksAreLostThenReacquiredUnderTheSameId) {
    ts::Scene s = reference_sensor_scene(256, 256, 40, 31337);
    ts::Random rng(12);
    s.spots = ts::grid_of_spots(16, 256, 256, 24, ts::GaussianSpot{1.8},
                                ts::flux_for_peak(ts::GaussianSpot{1.8}, 1000.0), 1.0, rng);
    for (auto& spot : s.spots) {
        spot.trajectory.vx_px_per_frame = 0.05;
        spot.trajectory.amplitude_x_px = 1.0;
        spot.trajectory.amplitude_y_px = 1.0;
        spot.trajectory.period_frames = 20.0;
        spot.trajectory.phase_y_rad = 1.0;
    }
    s.spots[3].hidden = {{10, 14}};
    s.spots[7].hidden = {{20, 20}};
    s.spots[11].hidden = {{5, 30}};
    s.spots[12].hidden = {{33, 34}, {36, 36}};
    const ts::SceneRenderer renderer(s);

    Tracker tracker;
    tracker.reserve(256, 256);
    std::vector<Spot> last_found(s.spots.size());
    std::vector<int> last_found_frame(s.spots.size(), -1);
    std::size_t blink_frames = 0;
    std::size_t reacquisitions = 0;
    for (int k = 0; k < s.frame_count; ++k) {
        const ts::Frame f = renderer.render(k);
        if (k == 0) {
            ASSERT_EQ(tracker.set_seeds(seeds_from_truth(f.truth, -0.5, 0.4)), TrackerError::kNone);
        }
        const auto spots = track_frame(tracker, f);
        ASSERT_EQ(spots.size(), s.spots.size());
        for (std::size_t i = 0; i < spots.size(); ++i) {
            const Spot& sp = spots[i];
            const ts::SpotTruth& t = f.truth[i];
            ASSERT_EQ(sp.id, t.id);
            const bool was_hidden = k > 0 && !s.spots[i].visible(k - 1);
            if (!t.visible) {
                ++blink_frames;
                EXPECT_EQ(sp.state, SpotState::kLost) << "frame " << k << " id " << sp.id << " is hidden";
                ASSERT_GE(last_found_frame[i], 0);
                // Not invented: exactly the last measured position.
                EXPECT_EQ(sp.x_px, last_found[i].x_px) << "frame " << k << " id " << sp.id;
                EXPECT_EQ(sp.y_px, last_found[i].y_px) << "frame " << k << " id " << sp.id;
                EXPECT_EQ(sp.intensity, 0.0);
                EXPECT_EQ(sp.frames_lost, static_cast<std::uint32_t>(k - last_found_frame[i]));
                continue;
            }
            const double err = std::hypot(sp.x_px - t.x_px, sp.y_px - t.y_px);
            if (was_hidden) {
                ++reacquisitions;
                EXPECT_EQ(sp.state, SpotState::kReacquired) << "frame " << k << " id " << sp.id;
            } else {
                EXPECT_EQ(sp.state, SpotState::kTracked) << "frame " << k << " id " << sp.id;
            }
            EXPECT_EQ(sp.frames_lost, 0u);
            EXPECT_LT(err, 0.3) << "frame " << k << " id " << sp.id;
            EXPECT_GT(sp.intensity, 0.0);
            last_found[i] = sp;
            last_found_frame[i] = k;
        }
    }
    EXPECT_EQ(blink_frames, 5u + 1u + 26u + 3u);
    EXPECT_EQ(reacquisitions, 5u);
}

}  // namespace
}  // namespace emask::tracker::accuracy
