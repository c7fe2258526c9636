#include "emask/test_support/scene.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <stdexcept>
#include <string>

namespace emask::test_support {

PointPx Trajectory::at(int frame) const {
    if (!path.empty()) {
        const auto k = static_cast<std::size_t>(std::clamp(frame, 0, static_cast<int>(path.size()) - 1));
        return path[k];
    }
    const double f = frame;
    PointPx p{start.x_px + vx_px_per_frame * f, start.y_px + vy_px_per_frame * f};
    if (period_frames > 0.0) {
        const double w = 2.0 * std::numbers::pi * f / period_frames;
        p.x_px += amplitude_x_px * std::sin(w + phase_x_rad);
        p.y_px += amplitude_y_px * std::sin(w + phase_y_rad);
    }
    return p;
}

bool SpotSpec::visible(int frame) const {
    return std::none_of(hidden.begin(), hidden.end(),
                        [frame](const FrameRange& r) { return r.contains(frame); });
}

double Sensor::variance_dn2(double expected_dn, bool include_quantization) const noexcept {
    const double shot = shot_noise ? std::max(expected_dn, 0.0) / gain_e_per_dn : 0.0;
    const double read = read_noise_e / gain_e_per_dn;
    return shot + read * read + (include_quantization ? 1.0 / 12.0 : 0.0);
}

std::uint32_t Frame::at(int x, int y) const noexcept {
    if (bits_per_pixel == 8) {
        return pixels8[static_cast<std::size_t>(y) * static_cast<std::size_t>(stride_bytes) +
                       static_cast<std::size_t>(x)];
    }
    return pixels16[static_cast<std::size_t>(y) * static_cast<std::size_t>(stride_bytes / 2) +
                    static_cast<std::size_t>(x)];
}

const SpotTruth* Frame::find(std::uint16_t id) const noexcept {
    for (const auto& t : truth) {
        if (t.id == id) return &t;
    }
    return nullptr;
}

namespace {

[[noreturn]] void invalid(const std::string& what) { throw std::invalid_argument("Scene: " + what); }

void validate(const Scene& s) {
    if (s.width_px <= 0 || s.height_px <= 0) invalid("width_px and height_px must be > 0");
    if (s.row_padding_px < 0) invalid("row_padding_px must be >= 0");
    if (s.frame_count < 1) invalid("frame_count must be >= 1");
    if (s.sensor.bits_per_pixel != 8 && s.sensor.bits_per_pixel != 16)
        invalid("sensor.bits_per_pixel must be 8 or 16");
    const double container_max = s.sensor.bits_per_pixel == 8 ? 255.0 : 65535.0;
    if (!(s.sensor.saturation_dn > 0.0) || s.sensor.saturation_dn > container_max) {
        invalid("sensor.saturation_dn must be in (0, " + std::to_string(static_cast<int>(container_max)) +
                "]");
    }
    if (!(s.sensor.gain_e_per_dn > 0.0)) invalid("sensor.gain_e_per_dn must be > 0");
    if (!(s.sensor.read_noise_e >= 0.0)) invalid("sensor.read_noise_e must be >= 0");
    std::set<std::uint16_t> ids;
    for (const auto& spot : s.spots) {
        if (!ids.insert(spot.id).second) invalid("duplicate spot id " + std::to_string(spot.id));
        if (!(spot.flux_dn >= 0.0)) invalid("spot " + std::to_string(spot.id) + " flux_dn must be >= 0");
    }
    for (const auto& g : s.glints) {
        if (!(g.sigma_major_px > 0.0) || !(g.sigma_minor_px > 0.0)) invalid("glint sigmas must be > 0");
    }
}

void add_glint(const Glint& g, int width, int height, std::vector<double>& image) {
    const int reach = static_cast<int>(std::ceil(4.0 * g.sigma_major_px + 1.0));
    const int cx = static_cast<int>(std::lround(g.centre.x_px));
    const int cy = static_cast<int>(std::lround(g.centre.y_px));
    const double c = std::cos(g.angle_rad);
    const double s = std::sin(g.angle_rad);
    constexpr int kSub = 4;
    for (int y = std::max(0, cy - reach); y <= std::min(height - 1, cy + reach); ++y) {
        for (int x = std::max(0, cx - reach); x <= std::min(width - 1, cx + reach); ++x) {
            double sum = 0.0;
            for (int b = 0; b < kSub; ++b) {
                for (int a = 0; a < kSub; ++a) {
                    const double dx = x - 0.5 + (a + 0.5) / kSub - g.centre.x_px;
                    const double dy = y - 0.5 + (b + 0.5) / kSub - g.centre.y_px;
                    const double u = (c * dx + s * dy) / g.sigma_major_px;
                    const double v = (-s * dx + c * dy) / g.sigma_minor_px;
                    sum += std::exp(-0.5 * (u * u + v * v));
                }
            }
            image[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                  static_cast<std::size_t>(x)] += g.peak_dn * sum / (kSub * kSub);
        }
    }
}

}  // namespace

SceneRenderer::SceneRenderer(Scene scene) : scene_(std::move(scene)) {
    validate(scene_);
    models_.reserve(scene_.spots.size());
    for (const auto& spot : scene_.spots) {
        try {
            models_.emplace_back(spot.shape, scene_.disc_supersampling);
        } catch (const std::invalid_argument& e) {
            invalid("spot " + std::to_string(spot.id) + ": " + e.what());
        }
    }
}

std::vector<SpotTruth> SceneRenderer::truth(int frame_index) const {
    std::vector<SpotTruth> out;
    out.reserve(scene_.spots.size());
    for (const auto& spot : scene_.spots) {
        const PointPx p = spot.trajectory.at(frame_index);
        out.push_back({spot.id, p.x_px, p.y_px, spot.visible(frame_index)});
    }
    return out;
}

std::vector<double> SceneRenderer::expected_dn(int frame_index) const {
    const int w = scene_.width_px;
    const int h = scene_.height_px;
    std::vector<double> image(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            image[static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x)] =
                scene_.background.at(x, y);
        }
    }
    PixelPatch patch;
    for (std::size_t k = 0; k < scene_.spots.size(); ++k) {
        const auto& spot = scene_.spots[k];
        if (!spot.visible(frame_index)) continue;
        const PointPx p = spot.trajectory.at(frame_index);
        models_[k].integrate(p.x_px, p.y_px, patch);
        const int x_lo = std::max(patch.x0, 0);
        const int x_hi = std::min(patch.x0 + patch.width, w);
        const int y_lo = std::max(patch.y0, 0);
        const int y_hi = std::min(patch.y0 + patch.height, h);
        for (int y = y_lo; y < y_hi; ++y) {
            for (int x = x_lo; x < x_hi; ++x) {
                image[static_cast<std::size_t>(y) * static_cast<std::size_t>(w) +
                      static_cast<std::size_t>(x)] += spot.flux_dn * patch.at(x, y);
            }
        }
    }
    for (const auto& g : scene_.glints) {
        if (g.frames.contains(frame_index)) add_glint(g, w, h, image);
    }
    return image;
}

Frame SceneRenderer::render(int frame_index) const {
    const Sensor& sensor = scene_.sensor;
    const int w = scene_.width_px;
    const int h = scene_.height_px;
    Frame frame;
    frame.index = frame_index;
    frame.width_px = w;
    frame.height_px = h;
    frame.bits_per_pixel = sensor.bits_per_pixel;
    const std::size_t stride_px = static_cast<std::size_t>(w + scene_.row_padding_px);
    const std::size_t bytes = sensor.bits_per_pixel == 8 ? 1 : 2;
    frame.stride_bytes = static_cast<std::ptrdiff_t>(stride_px * bytes);
    // Padding is filled with a marker value so that a reader that ignores the
    // stride sees garbage rather than plausible pixels.
    if (bytes == 1) {
        frame.pixels8.assign(stride_px * static_cast<std::size_t>(h), 0xA5);
    } else {
        frame.pixels16.assign(stride_px * static_cast<std::size_t>(h), 0xA5A5);
    }
    frame.truth = truth(frame_index);

    const std::vector<double> expected = expected_dn(frame_index);
    Random rng(Random::derive_seed(scene_.seed, static_cast<std::uint64_t>(frame_index)));
    const double gain = sensor.gain_e_per_dn;
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            const double mean_dn =
                std::max(0.0, expected[static_cast<std::size_t>(y) * static_cast<std::size_t>(w) +
                                       static_cast<std::size_t>(x)]);
            double electrons =
                sensor.shot_noise ? static_cast<double>(rng.poisson(mean_dn * gain)) : mean_dn * gain;
            if (sensor.read_noise_e > 0.0) electrons += sensor.read_noise_e * rng.normal();
            double dn = std::floor(electrons / gain + sensor.black_level_dn + 0.5);
            if (dn >= sensor.saturation_dn) {
                dn = std::floor(sensor.saturation_dn);
                ++frame.saturated_pixels;
            }
            dn = std::max(dn, 0.0);
            const std::size_t at = static_cast<std::size_t>(y) * stride_px + static_cast<std::size_t>(x);
            if (bytes == 1) {
                frame.pixels8[at] = static_cast<std::uint8_t>(dn);
            } else {
                frame.pixels16[at] = static_cast<std::uint16_t>(dn);
            }
        }
    }
    for (const auto& hot : scene_.hot_pixels) {
        if (hot.x < 0 || hot.y < 0 || hot.x >= w || hot.y >= h) continue;
        const double dn = std::clamp(std::floor(hot.value_dn + 0.5), 0.0, std::floor(sensor.saturation_dn));
        const std::size_t at = static_cast<std::size_t>(hot.y) * stride_px + static_cast<std::size_t>(hot.x);
        if (bytes == 1) {
            frame.pixels8[at] = static_cast<std::uint8_t>(dn);
        } else {
            frame.pixels16[at] = static_cast<std::uint16_t>(dn);
        }
    }
    return frame;
}

std::vector<Frame> SceneRenderer::render_all() const {
    std::vector<Frame> frames;
    frames.reserve(static_cast<std::size_t>(scene_.frame_count));
    for (int k = 0; k < scene_.frame_count; ++k) frames.push_back(render(k));
    return frames;
}

std::vector<SpotSpec> grid_of_spots(int count, int width_px, int height_px, int margin_px,
                                    const SpotShape& shape, double flux_dn, double jitter_px, Random& rng) {
    std::vector<SpotSpec> spots;
    if (count <= 0) return spots;
    const double usable_w = width_px - 2.0 * margin_px;
    const double usable_h = height_px - 2.0 * margin_px;
    // Columns so that cells are as square as the frame allows.
    int cols = std::max(1, static_cast<int>(std::lround(std::sqrt(count * usable_w / usable_h))));
    cols = std::min(cols, count);
    const int rows = (count + cols - 1) / cols;
    const double cell_w = usable_w / cols;
    const double cell_h = usable_h / rows;
    spots.reserve(static_cast<std::size_t>(count));
    for (int k = 0; k < count; ++k) {
        const int r = k / cols;
        const int c = k % cols;
        SpotSpec spot;
        spot.id = static_cast<std::uint16_t>(k);
        spot.shape = shape;
        spot.flux_dn = flux_dn;
        const double cx = margin_px + (c + 0.5) * cell_w;
        const double cy = margin_px + (r + 0.5) * cell_h;
        spot.trajectory.start = {
            std::floor(cx) + rng.uniform(-0.5, 0.5) + rng.uniform(-jitter_px, jitter_px),
            std::floor(cy) + rng.uniform(-0.5, 0.5) + rng.uniform(-jitter_px, jitter_px)};
        spots.push_back(std::move(spot));
    }
    return spots;
}

double flux_for_peak(const SpotShape& shape, double peak_dn) {
    return peak_dn / SpotModel(shape).peak_fraction();
}

}  // namespace emask::test_support
