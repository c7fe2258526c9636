// Latency percentiles: exact nearest-rank over every sample (the run's
// summary), and a fixed-size histogram for the running figures the viewer
// shows (no allocation per sample, a percentile in a few µs).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "live/live_feed.hpp"

namespace emask::host::live {

// The nearest-rank percentile of sorted samples: the value at 1-based rank
// ceil(p / 100 · n) (p in (0, 100]; p <= 0 gives the smallest). 0 for none.
double nearest_rank(const std::vector<double>& sorted, double percent);

// p50, p99 and max by nearest rank over every sample (sorted in place).
LatencySummary summarize_latencies(std::vector<double>& samples_us);

// 10 µs bins up to 1 s; samples beyond go to the last bin (max stays exact).
// Percentiles are the upper edge of the bin holding the nearest rank, so
// they are at most 10 µs above the exact figure.
class LatencyHistogram {
public:
    static constexpr double kBinUs = 10.0;
    static constexpr std::size_t kBins = 100000;

    void add(double latency_us) noexcept;
    LatencySummary summary() const noexcept;
    std::uint64_t samples() const noexcept { return samples_; }

private:
    double percentile(double percent) const noexcept;

    std::vector<std::uint32_t> bins_ = std::vector<std::uint32_t>(kBins, 0);
    std::uint64_t samples_ = 0;
    double max_us_ = 0;
};

}  // namespace emask::host::live
