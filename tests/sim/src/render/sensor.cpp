#include "sensor.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace emask::sim::render {

void Xoshiro256::reseed(std::uint64_t seed) noexcept {
    for (auto& word : s_) {
        // splitmix64: spreads any seed (also 0) over the whole state.
        seed += 0x9E3779B97F4A7C15ULL;
        std::uint64_t z = seed;
        z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
        z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
        word = z ^ (z >> 31U);
    }
}

namespace {

// Inverse of the standard normal CDF (Acklam's rational approximation,
// relative error < 1.2e-9), used once to fill the quantile table.
double normal_quantile(double p) {
    static constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,  -2.759285104469687e+02,
                                   1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
    static constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                                   6.680131188771972e+01, -1.328068155288572e+01};
    static constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                                   -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
    static constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                                   3.754408661907416e+00};
    constexpr double p_low = 0.02425;
    if (p < p_low) {
        const double q = std::sqrt(-2 * std::log(p));
        return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
               ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
    }
    if (p > 1 - p_low) {
        return -normal_quantile(1 - p);
    }
    const double q = p - 0.5;
    const double r = q * q;
    return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
           (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
}

}  // namespace

Sensor::Sensor(const SensorParams& params) : params_(params) {
    // Quantiles at the bin centres; then rescale so the table's variance is
    // exactly 1 (the truncated tails would otherwise make it 0.997).
    double sum_sq = 0;
    for (std::size_t i = 0; i < gauss_.size(); ++i) {
        const double q = normal_quantile((static_cast<double>(i) + 0.5) / static_cast<double>(gauss_.size()));
        gauss_[i] = static_cast<float>(q);
        sum_sq += q * q;
    }
    const auto scale = static_cast<float>(1.0 / std::sqrt(sum_sq / static_cast<double>(gauss_.size())));
    for (auto& g : gauss_) {
        g *= scale;
    }
}

float Sensor::expected_dn(float electrons, float analogue_gain) const noexcept {
    const float e = std::min(std::max(electrons, 0.0F), params_.full_well_e);
    return std::min(255.0F, e * params_.dn_per_e * analogue_gain);
}

void Sensor::expose_row(const float* electrons, const float* valid, std::size_t count, std::size_t channels,
                        float analogue_gain, Xoshiro256& rng, std::uint8_t* out) const noexcept {
    const float conv = params_.dn_per_e * analogue_gain;
    const float read_var = params_.read_noise_e * params_.read_noise_e;
    const float full_well = params_.full_well_e;
    constexpr std::uint64_t kMask = (std::uint64_t{1} << kGaussBits) - 1;
    // In blocks: first the random draws (a table lookup each, inherently
    // scalar), then the arithmetic on whole arrays, which the compiler turns
    // into SIMD (sqrt, min, max, convert). The noise pass is most of a
    // full-size frame's cost, so this is what keeps 1456x1088 RGB real-time.
    constexpr std::size_t kBlock = 240;  // whole pixels of 1 or 3 channels, whole draws of 4
    std::array<float, kBlock> g{};
    std::array<float, kBlock> e{};
    for (std::size_t start = 0; start < count; start += kBlock) {
        const std::size_t n = std::min(kBlock, count - start);
        for (std::size_t k = 0; k < n; k += 4) {
            std::uint64_t bits = rng.next() >> 16U;  // the top 48 bits: four 12-bit indices
            for (std::size_t j = 0; j < 4 && k + j < n; ++j) {
                g[k + j] = gauss_[bits & kMask];
                bits >>= kGaussBits;
            }
        }
        // Blocks hold whole pixels (kBlock is a multiple of 1 and 3), so the
        // pixel index advances without a division per sample.
        std::size_t pixel = start / channels;
        for (std::size_t k = 0; k < n; k += channels, ++pixel) {
            const bool lit = valid == nullptr || valid[pixel] > 0.0F;
            for (std::size_t c = 0; c < channels; ++c)
                e[k + c] = lit ? std::max(electrons[start + k + c], 0.0F) : 0.0F;
        }
        std::uint8_t* o = out + start;
        for (std::size_t k = 0; k < n; ++k) {
            // Shot noise (Poisson, Gaussian approximation) plus read noise;
            // the well saturates after the noise, so a full pixel reads 255.
            const float noisy = std::min(full_well, e[k] + std::sqrt(e[k] + read_var) * g[k]);
            const float dn = noisy * conv + 0.5F;
            o[k] = static_cast<std::uint8_t>(std::min(255.0F, std::max(0.0F, dn)));
        }
    }
}

}  // namespace emask::sim::render
