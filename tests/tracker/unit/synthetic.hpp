// Small noise-free (or lightly noisy) synthetic frames for the tracker's unit
// tests: pixel-integrated Gaussian spots on a planar background. The
// statistical accuracy tests use tests/support; these need exact control.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "emask/tracker/image_view.hpp"

namespace emask::tracker::unit {

struct SpotSpec {
    double x_px = 0;
    double y_px = 0;
    double sigma_px = 1.5;
    double peak_dn = 200;  // amplitude of the continuous Gaussian, DN
};

template <typename Pixel>
struct Image {
    int width = 0;
    int height = 0;
    int stride_px = 0;
    std::vector<Pixel> pixels;

    Image(int w, int h, int padding_px = 3) : width(w), height(h), stride_px(w + padding_px) {
        pixels.assign(static_cast<std::size_t>(stride_px) * std::max(h, 1), Pixel{0});
    }
    ImageView<Pixel> view() const {
        return ImageView<Pixel>(pixels.data(), width, height,
                                static_cast<std::ptrdiff_t>(stride_px * sizeof(Pixel)));
    }
    Pixel& at(int x, int y) { return pixels[static_cast<std::size_t>(y) * stride_px + x]; }
};

inline double pixel_fraction_1d(double sigma, double centre, int i) {
    const double k = 1.0 / (std::sqrt(2.0) * sigma);
    return 0.5 * (std::erf((i + 0.5 - centre) * k) - std::erf((i - 0.5 - centre) * k));
}

// Deterministic normal deviates (xorshift + Box-Muller), independent of the
// standard library's distributions.
class Noise {
public:
    explicit Noise(std::uint64_t seed) : state_(seed * 2654435761u + 1) {}
    double uniform() {
        state_ ^= state_ << 13;
        state_ ^= state_ >> 7;
        state_ ^= state_ << 17;
        return (static_cast<double>(state_ >> 11) + 0.5) / 9007199254740992.0;
    }
    double normal() {
        const double u = uniform(), v = uniform();
        return std::sqrt(-2.0 * std::log(u)) * std::cos(6.283185307179586 * v);
    }

private:
    std::uint64_t state_;
};

struct Render {
    double background_dn = 10;
    double gradient_x = 0;  // DN per px
    double gradient_y = 0;
    double noise_dn = 0;  // Gaussian noise RMS, DN
    std::uint64_t seed = 1;
};

template <typename Pixel>
Image<Pixel> render(int w, int h, const std::vector<SpotSpec>& spots, const Render& r = {}) {
    Image<Pixel> img(w, h);
    Noise noise(r.seed);
    constexpr double kMax = static_cast<double>(std::numeric_limits<Pixel>::max());
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            double v = r.background_dn + r.gradient_x * x + r.gradient_y * y;
            for (const SpotSpec& s : spots) {
                if (std::fabs(x - s.x_px) > 8 * s.sigma_px + 2 || std::fabs(y - s.y_px) > 8 * s.sigma_px + 2)
                    continue;
                const double flux = s.peak_dn * 2.0 * 3.141592653589793 * s.sigma_px * s.sigma_px;
                v += flux * pixel_fraction_1d(s.sigma_px, s.x_px, x) *
                     pixel_fraction_1d(s.sigma_px, s.y_px, y);
            }
            if (r.noise_dn > 0) v += r.noise_dn * noise.normal();
            img.at(x, y) = static_cast<Pixel>(std::clamp(std::round(v), 0.0, kMax));
        }
    }
    return img;
}

}  // namespace emask::tracker::unit
