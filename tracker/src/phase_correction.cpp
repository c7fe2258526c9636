#include "phase_correction.hpp"

#include <algorithm>
#include <cmath>

#include "window.hpp"

namespace emask::tracker::detail {

namespace {

double pixel_integral(double sigma, double centre, int i) noexcept {
    const double k = 1.0 / (std::sqrt(2.0) * sigma);
    return 0.5 * (std::erf((i + 0.5 - centre) * k) - std::erf((i - 0.5 - centre) * k));
}

}  // namespace

double PhaseCorrection::simulate_1d(double sigma, double u, double factor, double min_s,
                                    double* measured_sigma) noexcept {
    // Mirrors measure_centroid along one axis of a separable spot: the other
    // axis' weights cancel in every ratio the estimator forms.
    double x = u + 0.3;  // start off-centre, as a prediction would be
    double s = std::max(factor * std::sqrt(sigma * sigma + 1.0 / 12.0), min_s);
    double var = sigma * sigma;
    for (int it = 0; it < 60; ++it) {
        const int r = std::clamp(static_cast<int>(std::ceil(3.5 * s)), 2, kMaxWindowRadiusPx);
        const int ix = nearest_pixel(x);
        double s0 = 0, s1 = 0, s2 = 0;
        for (int i = ix - r; i <= ix + r; ++i) {
            const double d = i - x;
            const double w = std::exp(-0.5 * d * d / (s * s)) * pixel_integral(sigma, u, i);
            s0 += w;
            s1 += w * d;
            s2 += w * d * d;
        }
        const double m1 = s1 / s0;
        const double m = std::max(s2 / s0 - m1 * m1, 1e-9);
        const double ss = s * s;
        const double k = std::clamp(ss / std::max(ss - m, 1e-9), 1.0, 3.0);
        x += m1 * k;
        var = m < 0.95 * ss ? m * ss / (ss - m) : 19.0 * ss;
        s = std::max(factor * std::sqrt(var), min_s);
        if (std::fabs(m1 * k) < 1e-9 && it > 3) break;
    }
    if (measured_sigma) *measured_sigma = std::sqrt(var);
    return x;
}

void PhaseCorrection::build(double factor, double min_s) noexcept {
    for (int k = 0; k < kWidths; ++k) {
        const double sigma = kFirstWidthPx + kWidthStepPx * k;
        for (int p = 0; p < kPhases; ++p) {
            const double u = 0.5 * p / (kPhases - 1);
            double ms = 0;
            const double x = simulate_1d(sigma, u, factor, min_s, &ms);
            // Indexed by the true phase; apply() solves u = x - bias(u) for it.
            bias_[k][p] = x - u;
            measured_sigma_[k][p] = ms;
        }
    }
    built_ = true;
    needed_below_px_ = 0;
    for (int k = 0; k < kWidths; ++k) {
        double a = 0;
        for (int p = 0; p < kPhases; ++p) a = std::max(a, std::fabs(bias_[k][p]));
        if (a > 1e-4) needed_below_px_ = measured_sigma_[std::min(k + 1, kWidths - 1)][0];
    }
}

double PhaseCorrection::bias_px(double sigma_px, double phase_px) const noexcept {
    if (!built_ || !std::isfinite(sigma_px) || !std::isfinite(phase_px)) return 0;
    // Odd in the phase: fold to [0, 0.5].
    const double sign = phase_px < 0 ? -1.0 : 1.0;
    const double q = std::min(std::fabs(phase_px), 0.5) * 2.0 * (kPhases - 1);
    const int p = std::min(static_cast<int>(q), kPhases - 2);
    const double f = q - p;
    // At this phase, the row whose reported width brackets the measured one
    // (the reported width itself depends on the phase for small spots).
    auto width_at = [&](int k) { return (1 - f) * measured_sigma_[k][p] + f * measured_sigma_[k][p + 1]; };
    if (sigma_px < width_at(0) || sigma_px > width_at(kWidths - 1)) return 0;
    int k = 0;
    while (k + 2 < kWidths && width_at(k + 1) < sigma_px) ++k;
    const double w0 = width_at(k), w1 = width_at(k + 1);
    const double t = w1 > w0 ? std::clamp((sigma_px - w0) / (w1 - w0), 0.0, 1.0) : 0.0;
    const double a = (1 - f) * bias_[k][p] + f * bias_[k][p + 1];
    const double b = (1 - f) * bias_[k + 1][p] + f * bias_[k + 1][p + 1];
    return sign * ((1 - t) * a + t * b);
}

void PhaseCorrection::apply(CentroidResult& c) const noexcept {
    const double sx = std::sqrt(std::max(c.cxx, 0.0));
    const double sy = std::sqrt(std::max(c.cyy, 0.0));
    if (sx > needed_below_px_ && sy > needed_below_px_) return;
    // The table is indexed by the estimated phase; one fixed-point step
    // refines it to the corrected position's phase.
    for (double* v : {&c.x_px, &c.y_px}) {
        const double s = v == &c.x_px ? sx : sy;
        const double est = *v;
        double corr = est - bias_px(s, est - std::floor(est + 0.5));
        corr = est - bias_px(s, corr - std::floor(corr + 0.5));
        *v = corr;
    }
}

double PhaseCorrection::amplitude_px(double sigma_px) const noexcept {
    double a = 0;
    for (int p = 0; p < kPhases; ++p) a = std::max(a, std::fabs(bias_px(sigma_px, 0.5 * p / (kPhases - 1))));
    return a;
}

}  // namespace emask::tracker::detail
