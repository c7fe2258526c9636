// Deterministic random numbers for synthetic frames.
//
// Why our own distributions: std::mt19937_64's output sequence is fixed by the
// standard, but std::normal_distribution and std::poisson_distribution are not
// (libstdc++ and libc++ differ, and may change between versions), so a test
// that used them could change its frames, and its measured numbers, with the
// toolchain. Everything here is built on the engine's raw 64-bit output.
//
// Remaining dependency: the samplers call std::log, std::sqrt, std::exp and
// std::lgamma. sqrt is exact under IEEE 754; the others come from libm and are
// not required to be correctly rounded, so a different libm could in principle
// flip an accept/reject decision in the Poisson sampler (a last-ulp difference
// has to land exactly on a decision boundary). glibc has been stable here in
// practice; the accuracy tests compare against statistical bounds, never
// against golden pixel values, so they do not depend on bit identity.
#pragma once

#include <cstdint>
#include <random>

namespace emask::test_support {

class Random {
public:
    explicit Random(std::uint64_t seed) noexcept : engine_(seed) {}

    // A seed for stream `index` of a parent seed (splitmix64 finaliser), so
    // that frame k of a sequence can be rendered without rendering 0..k-1.
    static std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t index) noexcept;

    std::uint64_t next_u64() noexcept { return engine_(); }
    // Uniform in [0, 1) with 53 random bits.
    double uniform() noexcept;
    // Uniform in [lo, hi).
    double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform(); }
    // Standard normal (Marsaglia's polar method; the spare value is kept).
    double normal() noexcept;
    double normal(double mean, double sigma) noexcept { return mean + sigma * normal(); }
    // Poisson with mean `mean` (>= 0): multiplication method below 12,
    // Hörmann's transformed rejection with squeeze (PTRS, 1993) above.
    // Non-finite or negative means return 0.
    std::uint64_t poisson(double mean) noexcept;

private:
    std::uint64_t poisson_ptrs(double mean) noexcept;

    std::mt19937_64 engine_;
    double spare_normal_ = 0.0;
    bool has_spare_ = false;
};

}  // namespace emask::test_support
