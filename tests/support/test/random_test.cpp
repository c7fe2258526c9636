#include "emask/test_support/random.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

namespace emask::test_support {
namespace {

TEST(SupportRandom, SameSeedSameSequence) {
    Random a(42);
    Random b(42);
    for (int i = 0; i < 1000; ++i) {
        ASSERT_EQ(a.next_u64(), b.next_u64());
        ASSERT_EQ(a.normal(), b.normal());
        ASSERT_EQ(a.poisson(37.5), b.poisson(37.5));
    }
}

TEST(SupportRandom, EngineIsTheStandardMersenneTwister) {
    // The standard fixes the 10000th output of a default-seeded mt19937_64
    // ([rand.predef]); our determinism rests on that engine.
    Random r(5489u);
    std::uint64_t v = 0;
    for (int i = 0; i < 10000; ++i) v = r.next_u64();
    EXPECT_EQ(v, 9981545732273789042ULL);
}

TEST(SupportRandom, DerivedSeedsDiffer) {
    EXPECT_NE(Random::derive_seed(1, 0), Random::derive_seed(1, 1));
    EXPECT_NE(Random::derive_seed(1, 0), Random::derive_seed(2, 0));
    EXPECT_EQ(Random::derive_seed(7, 3), Random::derive_seed(7, 3));
}

TEST(SupportRandom, UniformIsInRangeWithMeanOneHalf) {
    Random r(1);
    constexpr int kN = 200000;
    double sum = 0.0;
    for (int i = 0; i < kN; ++i) {
        const double u = r.uniform();
        ASSERT_GE(u, 0.0);
        ASSERT_LT(u, 1.0);
        sum += u;
    }
    // SE of the mean = sqrt(1/12 / N) = 6.5e-4; allow 5 SE.
    EXPECT_NEAR(sum / kN, 0.5, 3.3e-3);
}

TEST(SupportRandom, NormalHasZeroMeanUnitVariance) {
    Random r(2);
    constexpr int kN = 400000;
    double sum = 0.0;
    double sum2 = 0.0;
    double sum4 = 0.0;
    for (int i = 0; i < kN; ++i) {
        const double z = r.normal();
        sum += z;
        sum2 += z * z;
        sum4 += z * z * z * z;
    }
    EXPECT_NEAR(sum / kN, 0.0, 5.0 / std::sqrt(kN));
    EXPECT_NEAR(sum2 / kN, 1.0, 5.0 * std::sqrt(2.0 / kN));
    EXPECT_NEAR(sum4 / kN, 3.0, 5.0 * std::sqrt(96.0 / kN));  // Var(z^4) = 105 - 9
}

double poisson_pmf(double mean, int k) { return std::exp(-mean + k * std::log(mean) - std::lgamma(k + 1.0)); }

class SupportRandomPoisson : public ::testing::TestWithParam<double> {};

TEST_P(SupportRandomPoisson, MomentsAndProbabilitiesMatch) {
    const double mean = GetParam();
    Random r(static_cast<std::uint64_t>(mean * 1000) + 3);
    constexpr int kN = 200000;
    double sum = 0.0;
    double sum2 = 0.0;
    const int mode = static_cast<int>(std::floor(mean));
    int at_mode = 0;
    int at_zero = 0;
    for (int i = 0; i < kN; ++i) {
        const auto k = r.poisson(mean);
        sum += static_cast<double>(k);
        sum2 += static_cast<double>(k) * static_cast<double>(k);
        if (static_cast<int>(k) == mode) ++at_mode;
        if (k == 0) ++at_zero;
    }
    const double m = sum / kN;
    const double var = sum2 / kN - m * m;
    EXPECT_NEAR(m, mean, 5.0 * std::sqrt(mean / kN));
    // SE of the sample variance ~ sqrt((2 mean^2 + mean) / N).
    EXPECT_NEAR(var, mean, 5.0 * std::sqrt((2.0 * mean * mean + mean) / kN));
    const double p_mode = poisson_pmf(mean, mode);
    EXPECT_NEAR(static_cast<double>(at_mode) / kN, p_mode, 5.0 * std::sqrt(p_mode * (1 - p_mode) / kN));
    if (mean < 20) {
        const double p0 = std::exp(-mean);
        EXPECT_NEAR(static_cast<double>(at_zero) / kN, p0, 5.0 * std::sqrt(p0 * (1 - p0) / kN) + 1e-6);
    }
}

// Both sides of the 12 switch between the two samplers, and the large means
// camera pixels have.
INSTANTIATE_TEST_SUITE_P(Means, SupportRandomPoisson,
                         ::testing::Values(0.3, 2.5, 11.9, 12.0, 40.0, 1000.0, 40000.0));

TEST(SupportRandom, PoissonOfNothingIsZero) {
    Random r(4);
    EXPECT_EQ(r.poisson(0.0), 0u);
    EXPECT_EQ(r.poisson(-3.0), 0u);
    EXPECT_EQ(r.poisson(std::nan("")), 0u);
}

}  // namespace
}  // namespace emask::test_support
