#include "live/latency_stats.hpp"

#include <algorithm>
#include <cmath>

namespace emask::host::live {

double nearest_rank(const std::vector<double>& sorted, double percent) {
    if (sorted.empty()) return 0;
    const double n = static_cast<double>(sorted.size());
    auto rank = static_cast<std::size_t>(std::ceil(percent / 100.0 * n));
    rank = std::clamp<std::size_t>(rank, 1, sorted.size());
    return sorted[rank - 1];
}

LatencySummary summarize_latencies(std::vector<double>& samples_us) {
    std::sort(samples_us.begin(), samples_us.end());
    LatencySummary s;
    s.samples = samples_us.size();
    if (samples_us.empty()) return s;
    s.p50_us = nearest_rank(samples_us, 50);
    s.p99_us = nearest_rank(samples_us, 99);
    s.max_us = samples_us.back();
    return s;
}

void LatencyHistogram::add(double latency_us) noexcept {
    if (!std::isfinite(latency_us)) return;
    const double v = std::max(0.0, latency_us);
    const auto bin = std::min<std::size_t>(static_cast<std::size_t>(v / kBinUs), kBins - 1);
    ++bins_[bin];
    ++samples_;
    max_us_ = std::max(max_us_, v);
}

double LatencyHistogram::percentile(double percent) const noexcept {
    if (samples_ == 0) return 0;
    auto rank = static_cast<std::uint64_t>(std::ceil(percent / 100.0 * static_cast<double>(samples_)));
    rank = std::clamp<std::uint64_t>(rank, 1, samples_);
    std::uint64_t seen = 0;
    for (std::size_t b = 0; b < kBins; ++b) {
        seen += bins_[b];
        if (seen >= rank) return std::min(max_us_, static_cast<double>(b + 1) * kBinUs);
    }
    return max_us_;
}

LatencySummary LatencyHistogram::summary() const noexcept {
    LatencySummary s;
    s.samples = samples_;
    s.p50_us = percentile(50);
    s.p99_us = percentile(99);
    s.max_us = max_us_;
    return s;
}

}  // namespace emask::host::live
