// The image sensor: electrons → digital numbers with shot noise, read noise,
// analogue gain, full-well saturation and 8-bit quantisation
// (docs/sim/render.md, "Sensor"). Allocation-free after construction.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace emask::sim::render {

struct SensorParams {
    float full_well_e = 10000.0F;        // saturation, electrons
    float read_noise_e = 4.0F;           // RMS, electrons (input-referred)
    float dn_per_e = 255.0F / 10000.0F;  // conversion at analogue gain 1: full well = 255 DN
};

// xoshiro256+ seeded through splitmix64: fast, and a frame's noise depends on
// its seed only.
class Xoshiro256 {
public:
    explicit Xoshiro256(std::uint64_t seed) noexcept { reseed(seed); }
    void reseed(std::uint64_t seed) noexcept;
    std::uint64_t next() noexcept {
        const std::uint64_t result = s_[0] + s_[3];
        const std::uint64_t t = s_[1] << 17U;
        s_[2] ^= s_[0];
        s_[3] ^= s_[1];
        s_[1] ^= s_[2];
        s_[0] ^= s_[3];
        s_[2] ^= t;
        s_[3] = (s_[3] << 45U) | (s_[3] >> 19U);
        return result;
    }

private:
    std::array<std::uint64_t, 4> s_{};
};

class Sensor {
public:
    explicit Sensor(const SensorParams& params);
    const SensorParams& params() const noexcept { return params_; }

    // Converts `count` electron values (`count` / `channels` pixels of
    // `channels` samples at `electrons`; a pixel reads as 0 electrons where
    // `valid` is not null and valid[pixel] <= 0) into bytes at `out`, noise
    // from `rng`.
    void expose_row(const float* electrons, const float* valid, std::size_t count, std::size_t channels,
                    float analogue_gain, Xoshiro256& rng, std::uint8_t* out) const noexcept;

    // Expected DN of a noiseless signal (saturation and clipping applied).
    float expected_dn(float electrons, float analogue_gain) const noexcept;

    static constexpr std::size_t kGaussBits = 12;  // a table of 4096 standard normal quantiles

private:
    SensorParams params_;
    std::array<float, std::size_t{1} << kGaussBits> gauss_{};
};

}  // namespace emask::sim::render
