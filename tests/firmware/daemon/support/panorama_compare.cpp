#include "panorama_compare.hpp"

#include <cmath>
#include <cstdint>

namespace emask::firmware::daemon::testing {
namespace {

// One truth texel and where the slit saw it, without the column shift.
struct Sample {
    std::uint32_t truth_index;  // row * columns + column in the truth
    std::uint32_t column;       // panorama column at shift 0
    std::uint32_t row0;         // panorama row above the sample
    float frac;                 // weight of row0 + 1
};

double truth_luma(const CylinderTruth& t, std::uint32_t i) {
    const std::uint8_t* p = &t.rgb[std::size_t{i} * 3];
    return 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
}

double pano_value(const Image8& p, std::uint32_t column, const Sample& s, std::uint32_t channel) {
    const std::uint8_t* a = p.at(column, s.row0);
    const std::uint8_t* b = p.at(column, s.row0 + 1);
    if (p.channels == 1 || channel == 3) {
        const double la = p.channels == 1 ? a[0] : 0.299 * a[0] + 0.587 * a[1] + 0.114 * a[2];
        const double lb = p.channels == 1 ? b[0] : 0.299 * b[0] + 0.587 * b[1] + 0.114 * b[2];
        return (1 - s.frac) * la + s.frac * lb;
    }
    return (1 - s.frac) * a[channel] + s.frac * b[channel];
}

std::uint32_t wrap(std::int64_t k, std::uint32_t n) {
    const auto m = static_cast<std::int64_t>(n);
    return static_cast<std::uint32_t>(((k % m) + m) % m);
}

// NCC between truth luma and panorama luma over the samples whose shifted
// column is filled; `mirror = false` uses the wrong convention.
double ncc_at(const Image8& pano, const std::vector<bool>& filled, const CylinderTruth& t,
              const std::vector<Sample>& samples, int shift, bool mirror) {
    double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0, n = 0;
    for (const Sample& s : samples) {
        std::uint32_t k = wrap(std::int64_t{s.column} + shift, pano.width);
        if (!mirror) {
            const std::uint32_t c = s.truth_index % t.columns;
            k = wrap(std::llround(static_cast<double>(c) * pano.width / t.columns), pano.width);
        }
        if (!filled.empty() && !filled[k]) continue;
        const double x = truth_luma(t, s.truth_index);
        const double y = pano_value(pano, k, s, 3);
        sx += x;
        sy += y;
        sxx += x * x;
        syy += y * y;
        sxy += x * y;
        n += 1;
    }
    if (n < 2) return 0;
    const double cov = sxy - sx * sy / n;
    const double vx = sxx - sx * sx / n;
    const double vy = syy - sy * sy / n;
    return vx > 0 && vy > 0 ? cov / std::sqrt(vx * vy) : 0;
}

// PSNR after one least-squares gain (the renderer's exposure x shading
// scale is not part of the texture), RGB or luma as the panorama holds.
double psnr_after_gain(const Image8& pano, const std::vector<bool>& filled, const CylinderTruth& t,
                       const std::vector<Sample>& samples, std::size_t& used) {
    const std::uint32_t channels = pano.channels == 1 ? 1 : 3;
    auto truth_value = [&](const Sample& s, std::uint32_t ch) {
        return channels == 1 ? truth_luma(t, s.truth_index)
                             : double(t.rgb[std::size_t{s.truth_index} * 3 + ch]);
    };
    double st = 0, sp = 0;
    used = 0;
    for (const Sample& s : samples) {
        if (!filled.empty() && !filled[s.column]) continue;
        ++used;
        for (std::uint32_t ch = 0; ch < channels; ++ch) {
            const double x = truth_value(s, ch);
            st += x * x;
            sp += x * pano_value(pano, s.column, s, channels == 1 ? 3 : ch);
        }
    }
    if (st <= 0) return 0;
    const double gain = sp / st;
    double se = 0, n = 0;
    for (const Sample& s : samples) {
        if (!filled.empty() && !filled[s.column]) continue;
        for (std::uint32_t ch = 0; ch < channels; ++ch) {
            const double e =
                pano_value(pano, s.column, s, channels == 1 ? 3 : ch) - gain * truth_value(s, ch);
            se += e * e;
            n += 1;
        }
    }
    if (se <= 0) return 99.0;
    return 10.0 * std::log10(255.0 * 255.0 / (se / n));
}

}  // namespace

std::vector<bool> filled_columns(const Image8& mask) {
    std::vector<bool> out(mask.width, false);
    for (std::uint32_t y = 0; y < mask.height; ++y)
        for (std::uint32_t x = 0; x < mask.width; ++x)
            if (mask.at(x, y)[0] != 0) out[x] = true;
    return out;
}

PanoramaComparison compare_panorama(const Image8& panorama, const std::vector<bool>& filled,
                                    const CylinderTruth& truth, const SlitCamera& camera, int max_shift) {
    PanoramaComparison out;
    if (panorama.width == 0 || panorama.height < 2 || truth.columns == 0) return out;
    // Every second truth row is plenty (1024 rows against ~1088 camera rows).
    std::vector<Sample> samples;
    const std::uint32_t n = panorama.width;
    for (std::uint32_t r = 0; r < truth.rows; r += 2) {
        const double y_mm = truth.y_top_mm - r * truth.y_step_mm;
        for (std::uint32_t c = 0; c < truth.columns; ++c) {
            const std::uint32_t i = r * truth.columns + c;
            const double radius = truth.radius_mm[i];
            if (radius <= 0) continue;
            const double v = camera.cy_px - camera.focal_px * y_mm / (camera.distance_mm - radius);
            if (v < 0 || v > panorama.height - 2.0) continue;
            const auto row0 = static_cast<std::uint32_t>(v);
            const double k = static_cast<double>(n) - static_cast<double>(c) * n / truth.columns;
            samples.push_back({i, wrap(std::llround(k), n), row0, static_cast<float>(v - row0)});
        }
    }
    const int span = 2 * max_shift + 1;
    std::vector<double> score(static_cast<std::size_t>(span));
    out.best_ncc = -2;
    for (int d = -max_shift; d <= max_shift; ++d) {
        const double s = ncc_at(panorama, filled, truth, samples, d, true);
        score[static_cast<std::size_t>(d + max_shift)] = s;
        if (s > out.best_ncc) {
            out.best_ncc = s;
            out.best_shift = d;
        }
    }
    out.shift_columns = out.best_shift;
    if (out.best_shift > -max_shift && out.best_shift < max_shift) {
        const double l = score[static_cast<std::size_t>(out.best_shift + max_shift - 1)];
        const double c = score[static_cast<std::size_t>(out.best_shift + max_shift)];
        const double r = score[static_cast<std::size_t>(out.best_shift + max_shift + 1)];
        const double den = l - 2 * c + r;
        if (den < 0) out.shift_columns = out.best_shift + 0.5 * (l - r) / den;
    }
    out.ncc_at_zero = score[static_cast<std::size_t>(max_shift)];
    out.unmirrored_ncc = ncc_at(panorama, filled, truth, samples, 0, false);
    out.psnr_db = psnr_after_gain(panorama, filled, truth, samples, out.samples);
    return out;
}

}  // namespace emask::firmware::daemon::testing
