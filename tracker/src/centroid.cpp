#include "centroid.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "column_kernel.hpp"
#include "window.hpp"

namespace emask::tracker::detail {

namespace {

double distance(double dx, double dy) noexcept { return std::sqrt(dx * dx + dy * dy); }

constexpr int kMaxSide = 2 * kMaxWindowRadiusPx + 1;
// Adaptive window half-size in weight sigmas: the weight is 1.1% at the edge,
// so the truncation costs nothing measurable (docs/tracker.md).
constexpr double kWindowSigmas = 3.0;
// Relative error of the Newton factor k (see the convergence test).
constexpr double kNewtonError = 0.05;

// Separable Gaussian weights along one axis.
struct AxisWeights {
    // Not zeroed (this is per pass): only the window's entries are written and read.
    std::array<float, kMaxSide> w;
    std::array<float, kMaxSide> d;  // pixel centre minus estimate, px
    double sq = 0;                  // sum of w^2 (for the SNR)
};

// exp(-1/s^2) for the last weight width (the same every pass while tracking).
struct RatioCache {
    double sigma = -1;
    double c = 0;
};

void make_weights(AxisWeights& a, int first, int last, double centre, double sigma,
                  RatioCache& cache) noexcept {
    // exp(-d^2 / 2s^2) by recurrence: w(d+1) = w(d) q(d), q(d+1) = q(d) c with
    // c = exp(-1/s^2), so two exp() per axis instead of one per pixel.
    const double k = 0.5 / (sigma * sigma);
    const double d0 = first - centre;
    double w = std::exp(-k * d0 * d0);
    if (cache.sigma != sigma) {
        cache.sigma = sigma;
        cache.c = std::exp(-2.0 * k);
    }
    const double c = cache.c;
    // q(d0) = exp(-k (2 d0 + 1)) = w(d0 + 1) / w(d0), from one more exp.
    double q = std::exp(-k * (2.0 * d0 + 1.0));
    double sq = 0;
    for (int i = first; i <= last; ++i) {
        const int j = i - first;
        a.w[j] = static_cast<float>(w);
        a.d[j] = static_cast<float>(i - centre);
        sq += w * w;
        w *= q;
        q *= c;
    }
    a.sq = sq;
}

int radius_for(const CentroidParams& p, double weight_sigma) noexcept {
    int r = p.fixed_radius_px;
    if (r <= 0) r = static_cast<int>(std::ceil(kWindowSigmas * weight_sigma));
    const int lo = std::max(1, p.min_radius_px);
    const int hi = std::clamp(p.max_radius_px, lo, kMaxWindowRadiusPx);
    if (p.fixed_radius_px > 0) return std::clamp(r, 1, kMaxWindowRadiusPx);
    return std::clamp(r, lo, hi);
}

// Spot variance from the weighted variance m of a Gaussian weighted by a
// Gaussian of variance s2: 1/m = 1/c + 1/s2.
double deconvolve(double m, double s2) noexcept {
    if (!(m > 0)) return 0;
    if (m >= 0.95 * s2) return 19.0 * s2;  // the weight is far too narrow: cap at 0.95 -> 19 s2
    return m * s2 / (s2 - m);
}

// Mean shift of a Gaussian of variance var centred at c when only [lo, hi]
// (relative to the window centre) is seen: sigma (phi(a) - phi(b)) / (Phi(b) - Phi(a)).
struct TruncationShift {
    bool applied = false;
    double shift_px = 0;
};

TruncationShift truncation_shift(double lo, double hi, double c, double var) noexcept {
    TruncationShift t;
    if (lo < -1e8 && hi > 1e8) return t;
    const double sd = std::sqrt(var);
    const double a = std::max((lo - c) / sd, -30.0);
    const double b = std::min((hi - c) / sd, 30.0);
    const double inv_sqrt2 = 0.7071067811865476;
    const double mass = 0.5 * (std::erf(b * inv_sqrt2) - std::erf(a * inv_sqrt2));
    if (!(mass > 1e-3)) return t;  // nearly all of it outside: nothing sensible to correct
    const double inv_sqrt_2pi = 0.3989422804014327;
    const double pa = inv_sqrt_2pi * std::exp(-0.5 * a * a);
    const double pb = inv_sqrt_2pi * std::exp(-0.5 * b * b);
    t.applied = true;
    t.shift_px = sd * (pa - pb) / mass;
    return t;
}

}  // namespace

template <typename Pixel>
CentroidResult measure_centroid(const ImageView<Pixel>& image, double x0_px, double y0_px,
                                const CentroidParams& p) noexcept {
    CentroidResult res;
    if (image.empty() || !std::isfinite(x0_px) || !std::isfinite(y0_px)) return res;
    const int width = image.width();
    const int height = image.height();
    if (x0_px < -0.5 || y0_px < -0.5 || x0_px >= width - 0.5 || y0_px >= height - 0.5) return res;

    double xc = x0_px;
    double yc = y0_px;
    double s = std::max(p.weight_sigma_px, p.min_weight_sigma_px);
    const double s_cap = 1.3 * s;
    const int max_iter = std::max(1, p.max_iterations);

    PlaneBackground bg;
    int bg_cx = 0, bg_cy = 0, bg_r = -1;
    AxisWeights wx;
    AxisWeights wy;
    RatioCache ratio_cache;
    // Per-column weighted and plain sums, one row as floats, the background's x ramp.
    std::array<float, kMaxSide + 32> col0, col1, col2, col_sum, buf, ramp;

    double last_mxy = 0, last_dxy = 0;
    double last_raw_sum = 0;
    for (int it = 0; it < max_iter; ++it) {
        const int r = radius_for(p, s);
        const int ix = nearest_pixel(xc);
        const int iy = nearest_pixel(yc);
        const Window win = clip_window(ix, iy, r, width, height);
        if (win.empty()) return res;
        // The background ring just outside the window; refit when the window moved.
        if (p.background != nullptr) {
            bg = *p.background;
        } else if (bg_r != r + 1 || std::abs(ix - bg_cx) > 1 || std::abs(iy - bg_cy) > 1) {
            res.background_fitted = true;
            bg_cx = ix;
            bg_cy = iy;
            bg_r = r + 1;
            bg = estimate_ring_background(image, ix, iy, bg_r, p.want_noise);
        }
        make_weights(wx, win.x0, win.x1, xc, s, ratio_cache);
        make_weights(wy, win.y0, win.y1, yc, s, ratio_cache);

        // Weighted sums of the background-subtracted pixels. The rows are
        // folded into per-column accumulators first (element-wise, so the
        // compiler vectorises it without reassociating a reduction), then the
        // columns are reduced once. The column loop runs to a multiple of 4.
        const int n = win.width();
        const int n_pad = (n + 3) & ~3;
        {
            constexpr int kLanes = 8;  // pixels per vector block of the conversion
            const int n_wide = (n + kLanes - 1) / kLanes * kLanes;
            for (int i = 0; i < std::max(n_pad, n_wide); ++i)
                ramp[i] = static_cast<float>(bg.gx * (win.x0 + i - bg.cx));
            ColumnJob job;
            job.win = win;
            job.first_pixel = reinterpret_cast<const std::uint8_t*>(image.row(win.y0) + win.x0);
            job.stride_bytes = image.stride_bytes();
            job.n_pad = n_pad;
            job.n_wide = n_wide;
            job.wide_ok = win.x0 + job.n_wide <= width;
            job.wy = wy.w.data();
            job.dy = wy.d.data();
            job.ramp = ramp.data();
            job.level = bg.level;
            job.gy = bg.gy;
            job.cy = bg.cy;
            job.buf = buf.data();
            job.col0 = col0.data();
            job.col1 = col1.data();
            job.col2 = col2.data();
            job.col_sum = col_sum.data();
            accumulate_columns<Pixel>(job);
        }
        // Columns n..n_pad may hold pixels past the window: every reduction
        // runs over i < n.
        double raw_sum = 0, s0 = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
        for (int i = 0; i < n; ++i) {
            const double w = wx.w[i];
            const double wd = w * wx.d[i];
            raw_sum += col_sum[i];
            s0 += w * col0[i];
            sx += wd * col0[i];
            sxx += wd * wx.d[i] * col0[i];
            sy += w * col1[i];
            sxy += wd * col1[i];
            syy += w * col2[i];
        }

        last_raw_sum = raw_sum;
        res.iterations = it + 1;
        res.radius_px = r;
        res.clipped = win.clipped;
        res.weight_sigma_px = s;
        res.weighted_flux = s0;
        if (!(s0 > 0) || !std::isfinite(s0)) {
            res.ok = false;
            return res;
        }

        double mx1 = sx / s0;
        double my1 = sy / s0;
        const double s2 = s * s;
        const double mxx = std::max(sxx / s0 - mx1 * mx1, 1e-6);
        const double myy = std::max(syy / s0 - my1 * my1, 1e-6);
        const double mxy = sxy / s0 - mx1 * my1;

        // The weighted mean moves only s2 / (s2 + c) of the way to the spot's
        // centre (product of Gaussians); scaling the step by the inverse
        // (Newton's step on the same fixed point) converges in two or three
        // passes instead of halving the error each pass.
        double kx = std::clamp(s2 / std::max(s2 - mxx, 1e-9), 1.0, 3.0);
        double ky = std::clamp(s2 / std::max(s2 - myy, 1e-9), 1.0, 3.0);
        if (win.clipped) {
            // The frame border cut the window: the missing tail would pull the
            // mean inwards. Model the weighted light as the Gaussian product
            // it is and remove the truncated Gaussian's mean shift.
            const double spot_var = std::pow(s / std::max(p.weight_factor, 0.1), 2);
            const double prod_var = spot_var * s2 / (spot_var + s2);
            const double k_model = std::clamp((spot_var + s2) / s2, 1.0, 3.0);
            // The product's centre offset d solves d = observed mean - shift(d).
            const double lo_x = win.x0 > ix - r ? win.x0 - 0.5 - xc : -1e9;
            const double hi_x = win.x1 < ix + r ? win.x1 + 0.5 - xc : 1e9;
            const double lo_y = win.y0 > iy - r ? win.y0 - 0.5 - yc : -1e9;
            const double hi_y = win.y1 < iy + r ? win.y1 + 0.5 - yc : 1e9;
            double dx = mx1, dy = my1;
            bool cut_x = false, cut_y = false;
            for (int k = 0; k < 4; ++k) {
                const TruncationShift tx = truncation_shift(lo_x, hi_x, dx, prod_var);
                const TruncationShift ty = truncation_shift(lo_y, hi_y, dy, prod_var);
                cut_x = tx.applied;
                cut_y = ty.applied;
                dx = mx1 - tx.shift_px;
                dy = my1 - ty.shift_px;
            }
            if (cut_x) {
                mx1 = dx;
                kx = k_model;
            }
            if (cut_y) {
                my1 = dy;
                ky = k_model;
            }
        }
        double stepx = mx1 * kx;
        double stepy = my1 * ky;
        const double max_step = 0.5 * r + 0.5;
        const double step_len = distance(stepx, stepy);
        if (step_len > max_step) {
            stepx *= max_step / step_len;
            stepy *= max_step / step_len;
        }
        xc += stepx;
        yc += stepy;

        // Spot covariance: invert the product-of-Gaussians relation along the
        // principal axes of the weighted covariance.
        const double tr = mxx + myy;
        const double det_term = std::sqrt(std::max(0.25 * (mxx - myy) * (mxx - myy) + mxy * mxy, 0.0));
        const double l1 = 0.5 * tr + det_term;
        const double l2 = std::max(0.5 * tr - det_term, 1e-6);
        const double c1 = deconvolve(l1, s2);
        const double c2 = deconvolve(l2, s2);
        res.cxx = c1;  // principal values for now; oriented after the loop
        res.cyy = c2;
        last_mxy = mxy;  // the orientation, likewise
        last_dxy = mxx - myy;
        res.sigma_px = std::sqrt(0.5 * (c1 + c2));
        res.size_px = std::sqrt(c1 + c2);
        res.roundness = c1 > 0 ? std::sqrt(std::clamp(c2 / c1, 0.0, 1.0)) : 0.0;
        const double noise = p.want_noise ? bg.noise : p.noise_dn;
        res.snr = noise > 0 ? s0 / (noise * std::sqrt(wx.sq * wy.sq)) : 0.0;

        if (!std::isfinite(xc) || !std::isfinite(yc) || distance(xc - x0_px, yc - y0_px) > p.max_travel_px ||
            xc < -0.5 || yc < -0.5 || xc >= width - 0.5 || yc >= height - 0.5) {
            res.ok = false;
            return res;
        }
        // Adapt the weight to the measured width, within [min, 1.3 x start]: a
        // neighbour's tail widens the measured width, a wider weight takes in
        // more of the neighbour, and unbounded this runs away to the pair's midpoint.
        if (p.adapt_weight) s = std::clamp(p.weight_factor * res.sigma_px, p.min_weight_sigma_px, s_cap);
        // Converged when this pass moved less than epsilon, or when the next
        // one would: the Newton step is exact for a Gaussian spot up to the
        // error of k (a few per cent from the measured second moment), so
        // after a step d the next is at most kNewtonError * d.
        const double moved = distance(stepx, stepy);
        if (moved < p.epsilon_px || moved * kNewtonError < 0.5 * p.epsilon_px) {
            res.converged = true;
            break;
        }
    }
    {
        // Orient the principal variances without trigonometry: for the
        // rotation that diagonalises the weighted covariance,
        // cos 2t = (mxx - myy) / h and sin 2t = 2 mxy / h.
        const double c1 = res.cxx, c2 = res.cyy;
        const double h = std::sqrt(last_dxy * last_dxy + 4.0 * last_mxy * last_mxy);
        const double cos2 = h > 0 ? last_dxy / h : 1.0;
        const double sin2 = h > 0 ? 2.0 * last_mxy / h : 0.0;
        const double mean = 0.5 * (c1 + c2), half = 0.5 * (c1 - c2);
        res.cxx = mean + half * cos2;
        res.cyy = mean - half * cos2;
        res.cxy = half * sin2;
    }
    res.x_px = xc;
    res.y_px = yc;
    res.background = bg;
    // Williams' integrated intensity: the unweighted sum of (I - b) over the
    // last window.
    res.intensity = last_raw_sum;
    res.ok = true;
    return res;
}

template CentroidResult measure_centroid(const ImageView<std::uint8_t>&, double, double,
                                         const CentroidParams&) noexcept;
template CentroidResult measure_centroid(const ImageView<std::uint16_t>&, double, double,
                                         const CentroidParams&) noexcept;

}  // namespace emask::tracker::detail
