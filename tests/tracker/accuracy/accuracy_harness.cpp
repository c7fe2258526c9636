#include "accuracy_harness.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>

namespace emask::tracker::accuracy {

Condition reference_condition() { return Condition{}; }

ts::Scene make_scene(const Condition& c) {
    ts::Scene s;
    s.width_px = c.width_px;
    s.height_px = c.height_px;
    s.row_padding_px = c.row_padding_px;
    s.frame_count = c.frame_count;
    s.seed = c.seed;
    s.sensor.bits_per_pixel = c.bits_per_pixel;
    s.sensor.saturation_dn = c.saturation_dn;
    s.sensor.gain_e_per_dn = c.gain_e_per_dn;
    s.sensor.read_noise_e = c.read_noise_e;
    s.sensor.black_level_dn = c.black_level_dn;
    s.background = c.background;
    ts::Random rng(ts::Random::derive_seed(c.seed, 0xB0B));
    const int margin = static_cast<int>(std::ceil(c.motion_amplitude_px)) + 16;
    s.spots = ts::grid_of_spots(c.spot_count, c.width_px, c.height_px, margin, c.shape,
                                ts::flux_for_peak(c.shape, c.peak_dn), 2.0, rng);
    for (auto& spot : s.spots) {
        spot.trajectory.amplitude_x_px = c.motion_amplitude_px;
        spot.trajectory.amplitude_y_px = c.motion_amplitude_px;
        spot.trajectory.period_frames = c.motion_period_frames;
        spot.trajectory.phase_x_rad = rng.uniform(0.0, 2.0 * std::numbers::pi);
        spot.trajectory.phase_y_rad = rng.uniform(0.0, 2.0 * std::numbers::pi);
    }
    return s;
}

Gray8View view8(const ts::Frame& f) { return Gray8View(f.data8(), f.width_px, f.height_px, f.stride_bytes); }
Gray16View view16(const ts::Frame& f) {
    return Gray16View(f.data16(), f.width_px, f.height_px, f.stride_bytes);
}

std::span<const Spot> track_frame(Tracker& t, const ts::Frame& f) {
    return f.bits_per_pixel == 8 ? t.track(view8(f)) : t.track(view16(f));
}

std::size_t detect_frame(Tracker& t, const ts::Frame& f) {
    return f.bits_per_pixel == 8 ? t.detect_and_seed(view8(f)) : t.detect_and_seed(view16(f));
}

std::vector<Seed> seeds_from_truth(std::span<const ts::SpotTruth> truth, double dx_px, double dy_px) {
    std::vector<Seed> seeds;
    seeds.reserve(truth.size());
    for (const auto& t : truth) seeds.push_back({t.id, t.x_px + dx_px, t.y_px + dy_px});
    return seeds;
}

ts::CrlbResult bound_at(const Condition& c, double x_px, double y_px) {
    ts::CrlbModel m;
    m.shape = c.shape;
    m.flux_dn = ts::flux_for_peak(c.shape, c.peak_dn);
    m.x_px = x_px;
    m.y_px = y_px;
    m.background_dn = c.background.at(x_px, y_px);
    m.gain_e_per_dn = c.gain_e_per_dn;
    m.read_noise_e = c.read_noise_e;
    m.frame_width_px = c.width_px;
    m.frame_height_px = c.height_px;
    return ts::cramer_rao_bound(m);
}

AccuracyResult measure_accuracy(const Condition& c, const TrackerConfig& config) {
    const ts::SceneRenderer renderer(make_scene(c));
    const ts::Scene& scene = renderer.scene();

    // The bound per spot, averaged over sub-pixel phase at the spot's mean
    // position (the background there; the motion changes it by < 0.1 DN).
    const ts::SpotModel model(c.shape, scene.disc_supersampling);
    const bool is_disc = std::holds_alternative<ts::DiscSpot>(c.shape);
    std::vector<ts::CrlbResult> bounds;
    for (const auto& spot : scene.spots) {
        ts::CrlbModel m;
        m.shape = c.shape;
        m.flux_dn = spot.flux_dn;
        m.x_px = spot.trajectory.start.x_px;
        m.y_px = spot.trajectory.start.y_px;
        m.background_dn = c.background.at(m.x_px, m.y_px);
        m.gain_e_per_dn = c.gain_e_per_dn;
        m.read_noise_e = c.read_noise_e;
        m.frame_width_px = c.width_px;
        m.frame_height_px = c.height_px;
        bounds.push_back(ts::cramer_rao_bound_phase_averaged(m, model, is_disc ? 3 : 4));
    }

    Tracker tracker(config);
    tracker.reserve(c.width_px, c.height_px);
    AccuracyResult r;
    double sx = 0, sy = 0, sxx = 0, syy = 0, bx = 0, by = 0;
    for (int k = 0; k < c.frame_count; ++k) {
        const ts::Frame frame = renderer.render(k);
        r.saturated_pixels += frame.saturated_pixels;
        if (k == 0) {
            const auto seeds = seeds_from_truth(frame.truth, 0.6, -0.4);
            EXPECT_EQ(tracker.set_seeds(seeds), TrackerError::kNone);
        }
        const auto spots = track_frame(tracker, frame);
        if (k == 0) continue;
        for (std::size_t i = 0; i < spots.size(); ++i) {
            const ts::SpotTruth* truth = frame.find(spots[i].id);
            if (truth == nullptr || !truth->visible) continue;
            if (spots[i].state == SpotState::kLost) {
                ++r.lost;
                continue;
            }
            const double ex = spots[i].x_px - truth->x_px;
            const double ey = spots[i].y_px - truth->y_px;
            sx += ex;
            sy += ey;
            sxx += ex * ex;
            syy += ey * ey;
            const auto& b = bounds[static_cast<std::size_t>(truth - frame.truth.data())];
            bx += b.sigma_x_px * b.sigma_x_px;
            by += b.sigma_y_px * b.sigma_y_px;
            ++r.measurements;
            const double e = std::hypot(ex, ey);
            if (e > r.worst_error_px) {
                r.worst_error_px = e;
                r.worst_spot = spots[i].id;
            }
        }
    }
    if (r.measurements > 0) {
        const double n = static_cast<double>(r.measurements);
        r.x = {sx / n, std::sqrt(sxx / n), std::sqrt(bx / n)};
        r.y = {sy / n, std::sqrt(syy / n), std::sqrt(by / n)};
        r.radial_rms_px = std::sqrt((sxx + syy) / n);
    }
    return r;
}

PlainMoment plain_first_moment(const ts::Frame& f, double x0_px, double y0_px, int radius_px,
                               double background_dn, int iterations) {
    PlainMoment m{x0_px, y0_px};
    for (int it = 0; it < iterations; ++it) {
        const int cx = static_cast<int>(std::lround(m.x_px));
        const int cy = static_cast<int>(std::lround(m.y_px));
        double s = 0, sx = 0, sy = 0;
        for (int y = std::max(0, cy - radius_px); y <= std::min(f.height_px - 1, cy + radius_px); ++y) {
            for (int x = std::max(0, cx - radius_px); x <= std::min(f.width_px - 1, cx + radius_px); ++x) {
                const double v = static_cast<double>(f.at(x, y)) - background_dn;
                s += v;
                sx += v * x;
                sy += v * y;
            }
        }
        if (!(s > 0)) break;
        m = {sx / s, sy / s};
    }
    return m;
}

std::string fmt(double v, int precision) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", precision, v);
    return buf;
}

void report(const std::string& key, double value) {
    ::testing::Test::RecordProperty(key, fmt(value, 5));
    std::printf("  %-44s %s\n", key.c_str(), fmt(value, 5).c_str());
}

}  // namespace emask::tracker::accuracy
