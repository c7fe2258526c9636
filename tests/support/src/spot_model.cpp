#include "emask/test_support/spot_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace emask::test_support {
namespace {

constexpr double kInvSqrt2 = 0.70710678118654752440;
constexpr double kInvSqrt2Pi = 0.39894228040143267794;

// Standard normal density.
double phi(double u) { return kInvSqrt2Pi * std::exp(-0.5 * u * u); }

// Fraction of a 1-D Gaussian (centre c, width sigma) on the pixel [i-0.5, i+0.5).
double gaussian_pixel_fraction(int i, double c, double sigma) {
    const double k = kInvSqrt2 / sigma;
    return 0.5 * (std::erf((i + 0.5 - c) * k) - std::erf((i - 0.5 - c) * k));
}

// d/dc of gaussian_pixel_fraction.
double gaussian_pixel_d_centre(int i, double c, double sigma) {
    return (phi((i - 0.5 - c) / sigma) - phi((i + 0.5 - c) / sigma)) / sigma;
}

// d/dsigma of gaussian_pixel_fraction.
double gaussian_pixel_d_sigma(int i, double c, double sigma) {
    const double u_hi = (i + 0.5 - c) / sigma;
    const double u_lo = (i - 0.5 - c) / sigma;
    return (u_lo * phi(u_lo) - u_hi * phi(u_hi)) / sigma;
}

// Intensity at distance r from the centre of a unit-intensity disc of radius
// R blurred by a Gaussian of sigma s: the Gaussian's mass over the disc,
//   f(r) = integral_{-R}^{R} phi_s(t - r) erf(sqrt(R^2 - t^2) / (sqrt2 s)) dt,
// integrated in t = R sin(theta) (smooth integrand) with Simpson's rule.
double blurred_disc_intensity(double r, double radius, double s) {
    const int n = std::max(200, 2 * static_cast<int>(std::ceil(5.0 * std::numbers::pi * radius / s)));
    const double h = std::numbers::pi / n;
    double sum = 0.0;
    for (int k = 0; k <= n; ++k) {
        const double theta = -0.5 * std::numbers::pi + k * h;
        const double t = radius * std::sin(theta);
        const double half_chord = radius * std::cos(theta);
        const double f = phi((t - r) / s) / s * std::erf(half_chord * kInvSqrt2 / s) * half_chord;
        const double w = (k == 0 || k == n) ? 1.0 : (k % 2 == 1 ? 4.0 : 2.0);
        sum += w * f;
    }
    return sum * h / 3.0;
}

}  // namespace

void PixelPatch::resize(int x0_px, int y0_px, int width_px, int height_px) {
    x0 = x0_px;
    y0 = y0_px;
    width = std::max(0, width_px);
    height = std::max(0, height_px);
    values.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 0.0);
}

double PixelPatch::sum() const {
    double s = 0.0;
    for (const double v : values) s += v;
    return s;
}

SpotModel::SpotModel(const SpotShape& shape, int supersampling)
    : shape_(shape), supersampling_(supersampling) {
    if (supersampling < 1 || supersampling > 64) {
        throw std::invalid_argument("SpotModel: supersampling must be in [1, 64]");
    }
    if (const auto* g = std::get_if<GaussianSpot>(&shape_)) {
        if (!(g->sigma_px > 0.0) || !std::isfinite(g->sigma_px)) {
            throw std::invalid_argument("SpotModel: GaussianSpot.sigma_px must be > 0");
        }
        support_radius_px_ = static_cast<int>(std::ceil(6.5 * g->sigma_px + 1.0));
        return;
    }
    const auto& d = std::get<DiscSpot>(shape_);
    if (!(d.radius_px > 0.0) || !std::isfinite(d.radius_px)) {
        throw std::invalid_argument("SpotModel: DiscSpot.radius_px must be > 0");
    }
    if (!(d.blur_sigma_px >= 0.0) || !std::isfinite(d.blur_sigma_px)) {
        throw std::invalid_argument("SpotModel: DiscSpot.blur_sigma_px must be >= 0");
    }
    support_radius_px_ = static_cast<int>(std::ceil(d.radius_px + 7.0 * d.blur_sigma_px + 1.0));
    if (d.blur_sigma_px > 0.0) {
        // Linear interpolation error ~ step^2 f''/8 with f'' ~ 1/s^2: step s/50 keeps it < 1e-4.
        table_step_px_ = std::min(0.005, d.blur_sigma_px / 50.0);
        const double r_max = d.radius_px + 7.0 * d.blur_sigma_px;
        const auto n = static_cast<std::size_t>(std::ceil(r_max / table_step_px_)) + 2;
        table_.resize(n);
        for (std::size_t k = 0; k < n; ++k) {
            table_[k] =
                blurred_disc_intensity(static_cast<double>(k) * table_step_px_, d.radius_px, d.blur_sigma_px);
        }
    }
}

double SpotModel::disc_profile(double r_px) const {
    const auto& d = std::get<DiscSpot>(shape_);
    if (table_.empty()) {
        // Sharp disc: coverage of one sub-square by the edge, linear in the signed distance.
        const double pitch = 1.0 / supersampling_;
        return std::clamp((d.radius_px - r_px) / pitch + 0.5, 0.0, 1.0);
    }
    const double u = r_px / table_step_px_;
    const auto k = static_cast<std::size_t>(u);
    if (k + 1 >= table_.size()) return 0.0;
    const double w = u - static_cast<double>(k);
    return table_[k] * (1.0 - w) + table_[k + 1] * w;
}

void SpotModel::integrate_window(double cx_px, double cy_px, PixelPatch& patch) const {
    std::fill(patch.values.begin(), patch.values.end(), 0.0);
    if (const auto* g = std::get_if<GaussianSpot>(&shape_)) {
        std::vector<double> ex(static_cast<std::size_t>(patch.width));
        for (int i = 0; i < patch.width; ++i) {
            ex[static_cast<std::size_t>(i)] = gaussian_pixel_fraction(patch.x0 + i, cx_px, g->sigma_px);
        }
        for (int j = 0; j < patch.height; ++j) {
            const double ey = gaussian_pixel_fraction(patch.y0 + j, cy_px, g->sigma_px);
            double* row = patch.values.data() + static_cast<std::size_t>(j) * patch.width;
            for (int i = 0; i < patch.width; ++i) row[i] = ex[static_cast<std::size_t>(i)] * ey;
        }
        return;
    }
    const auto& d = std::get<DiscSpot>(shape_);
    const int n = supersampling_;
    const double pitch = 1.0 / n;
    const double area = std::numbers::pi * d.radius_px * d.radius_px;
    const double per_sample = pitch * pitch / area;
    const double reach = d.radius_px + (table_.empty() ? pitch : 7.0 * d.blur_sigma_px);
    const double inner = d.radius_px - pitch;  // sharp disc: a pixel entirely inside is flat
    constexpr double kHalfDiagonal = 0.70710678118654752440;
    for (int j = 0; j < patch.height; ++j) {
        const double py = patch.y0 + j - cy_px;
        for (int i = 0; i < patch.width; ++i) {
            const double px = patch.x0 + i - cx_px;
            const double centre_r = std::hypot(px, py);
            if (centre_r - kHalfDiagonal > reach) continue;
            if (table_.empty() && centre_r + kHalfDiagonal < inner) {
                patch.values[static_cast<std::size_t>(j) * patch.width + i] = 1.0 / area;
                continue;
            }
            double s = 0.0;
            for (int b = 0; b < n; ++b) {
                const double sy = py - 0.5 + (b + 0.5) * pitch;
                for (int a = 0; a < n; ++a) {
                    const double sx = px - 0.5 + (a + 0.5) * pitch;
                    s += disc_profile(std::sqrt(sx * sx + sy * sy));
                }
            }
            patch.values[static_cast<std::size_t>(j) * patch.width + i] = s * per_sample;
        }
    }
}

void SpotModel::integrate(double cx_px, double cy_px, PixelPatch& patch) const {
    const int r = support_radius_px_;
    const int ix = static_cast<int>(std::lround(cx_px));
    const int iy = static_cast<int>(std::lround(cy_px));
    patch.resize(ix - r, iy - r, 2 * r + 1, 2 * r + 1);
    integrate_window(cx_px, cy_px, patch);
}

void SpotModel::accumulate(double cx_px, double cy_px, double flux, PixelPatch& patch) const {
    PixelPatch spot;
    integrate(cx_px, cy_px, spot);
    const int x_lo = std::max(spot.x0, patch.x0);
    const int x_hi = std::min(spot.x0 + spot.width, patch.x0 + patch.width);
    const int y_lo = std::max(spot.y0, patch.y0);
    const int y_hi = std::min(spot.y0 + spot.height, patch.y0 + patch.height);
    for (int y = y_lo; y < y_hi; ++y) {
        for (int x = x_lo; x < x_hi; ++x) patch.at(x, y) += flux * spot.at(x, y);
    }
}

void SpotModel::integrate_with_gradient(double cx_px, double cy_px, PixelPatch& value, PixelPatch& d_x,
                                        PixelPatch& d_y, PixelPatch* d_width) const {
    d_x.resize(value.x0, value.y0, value.width, value.height);
    d_y.resize(value.x0, value.y0, value.width, value.height);
    if (d_width != nullptr) d_width->resize(value.x0, value.y0, value.width, value.height);
    if (const auto* g = std::get_if<GaussianSpot>(&shape_)) {
        const double s = g->sigma_px;
        for (int j = 0; j < value.height; ++j) {
            const int y = value.y0 + j;
            const double ey = gaussian_pixel_fraction(y, cy_px, s);
            const double dey = gaussian_pixel_d_centre(y, cy_px, s);
            const double sey = gaussian_pixel_d_sigma(y, cy_px, s);
            for (int i = 0; i < value.width; ++i) {
                const int x = value.x0 + i;
                const double ex = gaussian_pixel_fraction(x, cx_px, s);
                const double dex = gaussian_pixel_d_centre(x, cx_px, s);
                value.at(x, y) = ex * ey;
                d_x.at(x, y) = dex * ey;
                d_y.at(x, y) = ex * dey;
                if (d_width != nullptr)
                    d_width->at(x, y) = gaussian_pixel_d_sigma(x, cx_px, s) * ey + ex * sey;
            }
        }
        return;
    }
    constexpr double h = 0.01;
    integrate_window(cx_px, cy_px, value);
    PixelPatch plus = value;
    PixelPatch minus = value;
    auto central = [&](PixelPatch& out) {
        for (std::size_t k = 0; k < out.values.size(); ++k) {
            out.values[k] = (plus.values[k] - minus.values[k]) / (2.0 * h);
        }
    };
    integrate_window(cx_px + h, cy_px, plus);
    integrate_window(cx_px - h, cy_px, minus);
    central(d_x);
    integrate_window(cx_px, cy_px + h, plus);
    integrate_window(cx_px, cy_px - h, minus);
    central(d_y);
    if (d_width != nullptr) {
        const auto& d = std::get<DiscSpot>(shape_);
        const SpotModel wider(DiscSpot{d.radius_px + h, d.blur_sigma_px}, supersampling_);
        const SpotModel narrower(DiscSpot{d.radius_px - h, d.blur_sigma_px}, supersampling_);
        wider.integrate_window(cx_px, cy_px, plus);
        narrower.integrate_window(cx_px, cy_px, minus);
        central(*d_width);
    }
}

double SpotModel::peak_fraction() const {
    PixelPatch patch;
    integrate(0.0, 0.0, patch);
    return patch.at(0, 0);
}

}  // namespace emask::test_support
