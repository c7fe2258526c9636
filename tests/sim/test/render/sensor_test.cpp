// The sensor model: flat-field statistics, saturation and repeatability.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "sensor.hpp"

namespace emask::sim::render {
namespace {

struct Stats {
    double mean = 0;
    double variance = 0;
};

Stats flat_field(float electrons, float gain, std::uint64_t seed) {
    const Sensor sensor({});
    Xoshiro256 rng(seed);
    constexpr std::size_t kCount = 200000;
    std::vector<float> in(kCount, electrons);
    std::vector<std::uint8_t> out(kCount);
    sensor.expose_row(in.data(), nullptr, kCount, 1, gain, rng, out.data());
    Stats s;
    for (const auto v : out) {
        s.mean += v;
    }
    s.mean /= kCount;
    for (const auto v : out) {
        s.variance += (v - s.mean) * (v - s.mean);
    }
    s.variance /= kCount - 1;
    return s;
}

TEST(Sensor, FlatFieldMeanAndShotNoise) {
    const SensorParams p;
    // 4000 e at gain 1: mean 102 DN, variance (4000 + 16) e² × conv² + 1/12 (quantisation).
    const Stats s = flat_field(4000.0F, 1.0F, 7);
    const double conv = p.dn_per_e;
    EXPECT_NEAR(s.mean, 4000.0 * conv, 0.05);
    const double expected_var = (4000.0 + 16.0) * conv * conv + 1.0 / 12.0;
    EXPECT_GT(s.variance, 0.93 * expected_var);
    EXPECT_LT(s.variance, 1.07 * expected_var);
}

TEST(Sensor, GainScalesSignalAndNoise) {
    const SensorParams p;
    const Stats s = flat_field(500.0F, 4.0F, 8);
    const double conv = p.dn_per_e * 4.0;
    EXPECT_NEAR(s.mean, 500.0 * conv, 0.05);
    const double expected_var = (500.0 + 16.0) * conv * conv + 1.0 / 12.0;
    EXPECT_GT(s.variance, 0.93 * expected_var);
    EXPECT_LT(s.variance, 1.07 * expected_var);
}

TEST(Sensor, SaturatesAtFullWell) {
    const Stats s = flat_field(30000.0F, 1.0F, 9);
    EXPECT_GT(s.mean, 254.0);
    EXPECT_LE(s.mean, 255.0);
    const Sensor sensor({});
    EXPECT_FLOAT_EQ(sensor.expected_dn(30000.0F, 1.0F), 255.0F);
    EXPECT_FLOAT_EQ(sensor.expected_dn(0.0F, 1.0F), 0.0F);
}

TEST(Sensor, SameSeedSameNoise) {
    const Sensor sensor({});
    std::vector<float> in(1000, 2000.0F);
    std::vector<std::uint8_t> a(1000), b(1000), c(1000);
    Xoshiro256 r1(42), r2(42), r3(43);
    sensor.expose_row(in.data(), nullptr, in.size(), 1, 1.0F, r1, a.data());
    sensor.expose_row(in.data(), nullptr, in.size(), 1, 1.0F, r2, b.data());
    sensor.expose_row(in.data(), nullptr, in.size(), 1, 1.0F, r3, c.data());
    EXPECT_EQ(a, b);
    EXPECT_NE(a, c);
}

}  // namespace
}  // namespace emask::sim::render
