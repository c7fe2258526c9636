#include "emask/test_support/crlb.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace emask::test_support {
namespace {

constexpr int kMaxParams = 5;
using Matrix = std::array<std::array<double, kMaxParams>, kMaxParams>;

// Inverts the leading n x n block of a symmetric positive-definite matrix by
// Gauss–Jordan elimination with partial pivoting. Returns false if singular.
bool invert(Matrix a, int n, Matrix& inv) {
    for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) inv[i][j] = i == j ? 1.0 : 0.0;
    }
    double scale = 0.0;
    for (int i = 0; i < n; ++i) scale = std::max(scale, std::fabs(a[i][i]));
    if (!(scale > 0.0)) return false;
    for (int col = 0; col < n; ++col) {
        int pivot = col;
        for (int r = col + 1; r < n; ++r) {
            if (std::fabs(a[r][col]) > std::fabs(a[pivot][col])) pivot = r;
        }
        if (!(std::fabs(a[pivot][col]) > 1e-14 * scale)) return false;
        std::swap(a[pivot], a[col]);
        std::swap(inv[pivot], inv[col]);
        const double d = a[col][col];
        for (int j = 0; j < n; ++j) {
            a[col][j] /= d;
            inv[col][j] /= d;
        }
        for (int r = 0; r < n; ++r) {
            if (r == col) continue;
            const double f = a[r][col];
            if (f == 0.0) continue;
            for (int j = 0; j < n; ++j) {
                a[r][j] -= f * a[col][j];
                inv[r][j] -= f * inv[col][j];
            }
        }
    }
    return true;
}

}  // namespace

CrlbResult cramer_rao_bound(const CrlbModel& m) {
    return cramer_rao_bound(m, SpotModel(m.shape, m.disc_supersampling));
}

CrlbResult cramer_rao_bound(const CrlbModel& m, const SpotModel& model) {
    if (!(m.gain_e_per_dn > 0.0)) throw std::invalid_argument("CrlbModel: gain_e_per_dn must be > 0");
    const int r = m.half_window_px > 0 ? m.half_window_px : model.support_radius_px();
    const int ix = static_cast<int>(std::lround(m.x_px));
    const int iy = static_cast<int>(std::lround(m.y_px));
    PixelPatch value;
    value.resize(ix - r, iy - r, 2 * r + 1, 2 * r + 1);
    PixelPatch d_x;
    PixelPatch d_y;
    PixelPatch d_w;
    model.integrate_with_gradient(m.x_px, m.y_px, value, d_x, d_y, m.estimate_width ? &d_w : nullptr);

    // Parameter order: x, y, then the estimated nuisances.
    enum Param { kX, kY, kFlux, kBackground, kWidth };
    std::array<int, kMaxParams> slot{};
    slot.fill(-1);
    int n = 0;
    slot[kX] = n++;
    slot[kY] = n++;
    if (m.estimate_flux) slot[kFlux] = n++;
    if (m.estimate_background) slot[kBackground] = n++;
    if (m.estimate_width) slot[kWidth] = n++;

    const double gain = m.gain_e_per_dn;
    const double read_dn = m.read_noise_e / gain;
    Matrix fisher{};
    for (int y = value.y0; y < value.y0 + value.height; ++y) {
        if (m.frame_height_px > 0 && (y < 0 || y >= m.frame_height_px)) continue;
        for (int x = value.x0; x < value.x0 + value.width; ++x) {
            if (m.frame_width_px > 0 && (x < 0 || x >= m.frame_width_px)) continue;
            const double mu = m.background_dn + m.flux_dn * value.at(x, y);
            const double var = (m.shot_noise ? std::max(mu, 0.0) / gain : 0.0) + read_dn * read_dn +
                               (m.include_quantization ? 1.0 / 12.0 : 0.0);
            if (!(var > 0.0)) continue;  // a noiseless pixel: no finite information model
            std::array<double, kMaxParams> g{};
            g[static_cast<std::size_t>(slot[kX])] = m.flux_dn * d_x.at(x, y);
            g[static_cast<std::size_t>(slot[kY])] = m.flux_dn * d_y.at(x, y);
            if (slot[kFlux] >= 0) g[static_cast<std::size_t>(slot[kFlux])] = value.at(x, y);
            if (slot[kBackground] >= 0) g[static_cast<std::size_t>(slot[kBackground])] = 1.0;
            if (slot[kWidth] >= 0) g[static_cast<std::size_t>(slot[kWidth])] = m.flux_dn * d_w.at(x, y);
            for (int a = 0; a < n; ++a) {
                for (int b = 0; b < n; ++b) fisher[a][b] += g[a] * g[b] / var;
            }
        }
    }
    Matrix inv{};
    CrlbResult out;
    if (!invert(fisher, n, inv)) return out;
    auto sigma = [&](int p) { return slot[p] >= 0 ? std::sqrt(std::max(0.0, inv[slot[p]][slot[p]])) : 0.0; };
    out.valid = inv[0][0] > 0.0 && inv[1][1] > 0.0;
    out.sigma_x_px = sigma(kX);
    out.sigma_y_px = sigma(kY);
    out.sigma_flux_dn = sigma(kFlux);
    out.sigma_background_dn = sigma(kBackground);
    out.sigma_width_px = sigma(kWidth);
    return out;
}

CrlbResult cramer_rao_bound_phase_averaged(const CrlbModel& model, int phases) {
    return cramer_rao_bound_phase_averaged(model, SpotModel(model.shape, model.disc_supersampling), phases);
}

CrlbResult cramer_rao_bound_phase_averaged(const CrlbModel& model, const SpotModel& spot, int phases) {
    phases = std::max(1, phases);
    double vx = 0.0;
    double vy = 0.0;
    double vf = 0.0;
    double vb = 0.0;
    double vw = 0.0;
    CrlbModel m = model;
    const double x0 = std::floor(model.x_px + 0.5) - 0.5;
    const double y0 = std::floor(model.y_px + 0.5) - 0.5;
    for (int j = 0; j < phases; ++j) {
        for (int i = 0; i < phases; ++i) {
            m.x_px = x0 + (i + 0.5) / phases;
            m.y_px = y0 + (j + 0.5) / phases;
            const CrlbResult r = cramer_rao_bound(m, spot);
            if (!r.valid) return CrlbResult{};
            vx += r.sigma_x_px * r.sigma_x_px;
            vy += r.sigma_y_px * r.sigma_y_px;
            vf += r.sigma_flux_dn * r.sigma_flux_dn;
            vb += r.sigma_background_dn * r.sigma_background_dn;
            vw += r.sigma_width_px * r.sigma_width_px;
        }
    }
    const double count = static_cast<double>(phases) * phases;
    CrlbResult out;
    out.valid = true;
    out.sigma_x_px = std::sqrt(vx / count);
    out.sigma_y_px = std::sqrt(vy / count);
    out.sigma_flux_dn = std::sqrt(vf / count);
    out.sigma_background_dn = std::sqrt(vb / count);
    out.sigma_width_px = std::sqrt(vw / count);
    return out;
}

}  // namespace emask::test_support
