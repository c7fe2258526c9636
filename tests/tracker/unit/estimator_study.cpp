// A development tool (not a test): the tracker's centroid error on synthetic
// frames against the Cramér–Rao bound, for one condition given on the command
// line. The figures in docs/tracker.md were measured with it.
//
//   tracker_estimator_study sigma peak_dn bits background_dn gradient_dn_per_px
//                           gain_e_per_dn read_noise_e weight_factor trials [frames]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "emask/test_support/crlb.hpp"
#include "emask/test_support/random.hpp"
#include "emask/test_support/scene.hpp"
#include "emask/tracker/tracker.hpp"

namespace ts = emask::test_support;
namespace tr = emask::tracker;

int main(int argc, char** argv) {
    if (argc < 10) {
        std::fprintf(stderr, "usage: %s sigma peak bits bg grad gain read factor trials [frames]\n", argv[0]);
        return 2;
    }
    const double sigma = std::atof(argv[1]);
    const double peak = std::atof(argv[2]);
    const int bits = std::atoi(argv[3]);
    const double bg = std::atof(argv[4]);
    const double grad = std::atof(argv[5]);
    const double gain = std::atof(argv[6]);
    const double read = std::atof(argv[7]);
    const double factor = std::atof(argv[8]);
    const int trials = std::atoi(argv[9]);
    const int frames = argc > 10 ? std::atoi(argv[10]) : 1;

    const ts::SpotShape shape = ts::GaussianSpot{sigma};
    const double flux = ts::flux_for_peak(shape, peak);
    ts::Random rng(12345);
    double se = 0, sx = 0, sy = 0, crlb_var = 0;
    long n = 0;
    int lost = 0;
    for (int t = 0; t < trials; ++t) {
        ts::Scene scene;
        scene.width_px = 64;
        scene.height_px = 64;
        scene.frame_count = frames;
        scene.seed = 1000 + t;
        scene.sensor.bits_per_pixel = bits;
        scene.sensor.gain_e_per_dn = gain;
        scene.sensor.read_noise_e = read;
        scene.sensor.saturation_dn = bits == 8 ? 255 : 65535;
        scene.background.level_dn = bg - grad * 32;
        scene.background.gradient_x_dn_per_px = grad;
        scene.background.gradient_y_dn_per_px = 0.5 * grad;
        ts::SpotSpec spot;
        spot.id = 7;
        spot.shape = shape;
        spot.flux_dn = flux;
        spot.trajectory.start = {31.5 + rng.uniform(-0.5, 0.5), 31.5 + rng.uniform(-0.5, 0.5)};
        scene.spots.push_back(spot);
        const ts::SceneRenderer renderer(scene);
        tr::TrackerConfig cfg;
        cfg.weight_sigma_factor = factor;
        tr::Tracker tracker(cfg);
        const tr::Seed seed{7, spot.trajectory.start.x_px + rng.uniform(-1.5, 1.5),
                            spot.trajectory.start.y_px + rng.uniform(-1.5, 1.5)};
        tracker.set_seeds({&seed, 1});
        for (int f = 0; f < frames; ++f) {
            const ts::Frame fr = renderer.render(f);
            std::span<const tr::Spot> out;
            if (bits == 8)
                out = tracker.track(tr::Gray8View(fr.data8(), fr.width_px, fr.height_px, fr.stride_bytes));
            else
                out = tracker.track(tr::Gray16View(fr.data16(), fr.width_px, fr.height_px, fr.stride_bytes));
            if (out[0].state == tr::SpotState::kLost) {
                ++lost;
                continue;
            }
            const double ex = out[0].x_px - spot.trajectory.start.x_px;
            const double ey = out[0].y_px - spot.trajectory.start.y_px;
            se += ex * ex + ey * ey;
            sx += ex;
            sy += ey;
            ++n;
        }
        ts::CrlbModel m;
        m.shape = shape;
        m.flux_dn = flux;
        m.x_px = spot.trajectory.start.x_px;
        m.y_px = spot.trajectory.start.y_px;
        m.background_dn = bg;
        m.gain_e_per_dn = gain;
        m.read_noise_e = read;
        const ts::CrlbResult c = ts::cramer_rao_bound(m);
        crlb_var += 0.5 * (c.sigma_x_px * c.sigma_x_px + c.sigma_y_px * c.sigma_y_px);
    }
    const double rms = std::sqrt(se / (2.0 * n));  // per axis
    const double crlb = std::sqrt(crlb_var / trials);
    std::printf(
        "sigma=%.2f peak=%.0f bits=%d bg=%.0f grad=%.2f gain=%.1f read=%.1f factor=%.2f: "
        "rms/axis=%.4f bias=(%.4f,%.4f) crlb=%.4f ratio=%.3f lost=%d\n",
        sigma, peak, bits, bg, grad, gain, read, factor, rms, sx / n, sy / n, crlb, rms / crlb, lost);
    return 0;
}
