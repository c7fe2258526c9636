// Synthetic frames of retroreflective spots with known sub-pixel truth.
//
// Image model, per pixel k (DN = digital number, e- = electrons):
//   expected_k  = background(x, y) + sum over visible spots of flux_dn * fraction_k
//                 + glints                                   (photons, in DN)
//   electrons_k = Poisson(expected_k * gain_e_per_dn)         (shot noise)
//               + Normal(0, read_noise_e)                     (read noise)
//   value_k     = clamp(round(electrons_k / gain + black_level_dn), 0, saturation_dn)
// Hot pixels then replace their pixel's value. Spots are pixel-integrated
// (spot_model.hpp); (0,0) is the centre of the top-left pixel.
//
// Deterministic: frame k of a scene depends only on the scene and k (its
// noise stream is seeded from Random::derive_seed(scene.seed, k)).
#pragma once

#include <climits>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "emask/test_support/random.hpp"
#include "emask/test_support/spot_model.hpp"

namespace emask::test_support {

struct PointPx {
    double x_px = 0.0;
    double y_px = 0.0;
};

// Frames first..last inclusive.
struct FrameRange {
    int first = 0;
    int last = INT_MAX;
    bool contains(int frame) const noexcept { return frame >= first && frame <= last; }
};

// Where a spot is in each frame: either an explicit path (one point per frame;
// frames past its end stay at the last point) or
//   start + velocity * f + amplitude * sin(2 pi f / period + phase)   per axis.
struct Trajectory {
    PointPx start;
    double vx_px_per_frame = 0.0;
    double vy_px_per_frame = 0.0;
    double amplitude_x_px = 0.0;
    double amplitude_y_px = 0.0;
    double period_frames = 0.0;  // 0 = no oscillation
    double phase_x_rad = 0.0;
    double phase_y_rad = 0.0;
    std::vector<PointPx> path;

    PointPx at(int frame) const;
};

struct SpotSpec {
    std::uint16_t id = 0;
    SpotShape shape = GaussianSpot{};
    double flux_dn = 10000.0;  // integrated signal, DN summed over all pixels
    Trajectory trajectory;
    std::vector<FrameRange> hidden;  // blinks: frames in which the spot is absent

    bool visible(int frame) const;
};

// A single pixel stuck at a value (DN), in every frame.
struct HotPixel {
    int x = 0;
    int y = 0;
    double value_dn = 255.0;
};

// A specular glint: an elongated Gaussian streak (rendered with 4x4
// supersampling) -- bright like a spot, but not round.
struct Glint {
    PointPx centre;
    double sigma_major_px = 6.0;
    double sigma_minor_px = 0.8;
    double angle_rad = 0.0;  // major axis direction, from +x towards +y
    double peak_dn = 200.0;
    FrameRange frames;
};

// Ambient light on the skin: a plane, in DN (with shot noise).
struct Background {
    double level_dn = 0.0;  // at pixel (0, 0)
    double gradient_x_dn_per_px = 0.0;
    double gradient_y_dn_per_px = 0.0;
    double at(double x_px, double y_px) const noexcept {
        return level_dn + gradient_x_dn_per_px * x_px + gradient_y_dn_per_px * y_px;
    }
};

struct Sensor {
    int bits_per_pixel = 8;        // container: 8 or 16
    double gain_e_per_dn = 4.0;    // electrons per DN
    double read_noise_e = 3.0;     // RMS, electrons; 0 = none
    double black_level_dn = 0.0;   // offset added after the noise (no shot noise)
    double saturation_dn = 255.0;  // clip level, <= the container's maximum
    bool shot_noise = true;        // false: electrons = expected (only read noise, quantisation)

    // Per-pixel noise variance in DN^2 for an expected photon signal (DN), in
    // the approximation the Cramér-Rao bound uses: shot + read^2 (+ 1/12 of
    // quantisation).
    double variance_dn2(double expected_dn, bool include_quantization) const noexcept;
};

struct Scene {
    int width_px = 256;
    int height_px = 256;
    int row_padding_px = 0;  // stride = (width + padding) pixels
    int frame_count = 1;
    std::uint64_t seed = 1;
    Sensor sensor;
    Background background;
    std::vector<SpotSpec> spots;
    std::vector<HotPixel> hot_pixels;
    std::vector<Glint> glints;
    int disc_supersampling = 16;
};

struct SpotTruth {
    std::uint16_t id = 0;
    double x_px = 0.0;
    double y_px = 0.0;
    bool visible = false;
};

// One rendered frame: 8- or 16-bit pixels with a stride, plus ground truth.
struct Frame {
    int index = 0;
    int width_px = 0;
    int height_px = 0;
    int bits_per_pixel = 8;
    std::ptrdiff_t stride_bytes = 0;
    std::vector<std::uint8_t> pixels8;    // when bits_per_pixel == 8
    std::vector<std::uint16_t> pixels16;  // when bits_per_pixel == 16
    std::vector<SpotTruth> truth;         // scene order
    std::size_t saturated_pixels = 0;     // pixels clipped at saturation_dn

    const std::uint8_t* data8() const noexcept { return pixels8.data(); }
    const std::uint16_t* data16() const noexcept { return pixels16.data(); }
    std::uint32_t at(int x, int y) const noexcept;
    const SpotTruth* find(std::uint16_t id) const noexcept;
};

class SceneRenderer {
public:
    // Throws std::invalid_argument naming the field for an invalid scene
    // (size <= 0, bits not 8/16, saturation above the container, gain <= 0,
    // duplicate spot id, bad shape).
    explicit SceneRenderer(Scene scene);

    const Scene& scene() const noexcept { return scene_; }

    // Truth of frame `frame_index` (visible = not hidden in that frame).
    std::vector<SpotTruth> truth(int frame_index) const;

    // The noise-free photon signal in DN (background + spots + glints), row-major
    // width x height without padding, before noise, quantisation and clipping.
    std::vector<double> expected_dn(int frame_index) const;

    Frame render(int frame_index) const;
    std::vector<Frame> render_all() const;

private:
    Scene scene_;
    std::vector<SpotModel> models_;  // one per scene_.spots entry
};

// Convenience: `count` spots on a near-square grid filling the frame with
// `margin_px` kept clear at the borders, each displaced from its cell centre by
// a random sub-pixel phase and up to jitter_px, ids 0..count-1 in raster order.
std::vector<SpotSpec> grid_of_spots(int count, int width_px, int height_px, int margin_px,
                                    const SpotShape& shape, double flux_dn, double jitter_px, Random& rng);

// Flux (DN) that puts peak_dn on the central pixel of a pixel-centred spot.
double flux_for_peak(const SpotShape& shape, double peak_dn);

}  // namespace emask::test_support
