#include "daemon/pipeline/latency.hpp"

#include <algorithm>
#include <cmath>

namespace emask::firmware::daemon {

namespace {

// later - earlier, or nothing when a stamp is missing or out of order.
bool difference_us(drivers::MonotonicUs later, drivers::MonotonicUs earlier, std::uint64_t& out) noexcept {
    if (later == 0 || earlier == 0 || later < earlier) return false;
    out = later - earlier;
    return true;
}

void add_difference(LatencyHistogram& histogram, drivers::MonotonicUs later,
                    drivers::MonotonicUs earlier) noexcept {
    std::uint64_t us = 0;
    if (difference_us(later, earlier, us)) {
        histogram.add(us);
    } else {
        histogram.add_invalid();
    }
}

nlohmann::json percentiles_json(const LatencyPercentiles& p) {
    return {{"count", p.count}, {"p50", p.p50_us}, {"p90", p.p90_us},
            {"p99", p.p99_us},  {"max", p.max_us}, {"invalid", p.invalid}};
}

}  // namespace

LatencyHistogram::LatencyHistogram() : bins_(std::make_unique<std::atomic<std::uint64_t>[]>(kBins)) {
    reset();
}

std::size_t LatencyHistogram::bin_of(std::uint64_t latency_us) noexcept {
    if (latency_us < kFineLimitUs) return static_cast<std::size_t>(latency_us);
    if (latency_us < kCoarseLimitUs)
        return static_cast<std::size_t>(kFineLimitUs + (latency_us - kFineLimitUs) / kCoarseBinUs);
    return kBins - 1;
}

double LatencyHistogram::lower_edge_us(std::size_t bin) noexcept {
    if (bin < kFineLimitUs) return static_cast<double>(bin);
    if (bin < kBins - 1) return static_cast<double>(kFineLimitUs + (bin - kFineLimitUs) * kCoarseBinUs);
    return static_cast<double>(kCoarseLimitUs);
}

void LatencyHistogram::add(std::uint64_t latency_us) noexcept {
    bins_[bin_of(latency_us)].fetch_add(1, std::memory_order_relaxed);
    std::uint64_t seen = max_us_.load(std::memory_order_relaxed);
    while (latency_us > seen && !max_us_.compare_exchange_weak(seen, latency_us, std::memory_order_relaxed)) {
    }
}

void LatencyHistogram::add_invalid() noexcept { invalid_.fetch_add(1, std::memory_order_relaxed); }

void LatencyHistogram::reset() noexcept {
    for (std::size_t i = 0; i < kBins; ++i) bins_[i].store(0, std::memory_order_relaxed);
    max_us_.store(0, std::memory_order_relaxed);
    invalid_.store(0, std::memory_order_relaxed);
}

LatencyPercentiles LatencyHistogram::percentiles() const {
    // A snapshot of the bins; samples recorded meanwhile may or may not be in
    // it, which shifts a percentile by at most those samples.
    std::vector<std::uint64_t> counts(kBins);
    std::uint64_t total = 0;
    for (std::size_t i = 0; i < kBins; ++i) {
        counts[i] = bins_[i].load(std::memory_order_relaxed);
        total += counts[i];
    }
    LatencyPercentiles p;
    p.count = total;
    p.invalid = invalid_.load(std::memory_order_relaxed);
    p.max_us = static_cast<double>(max_us_.load(std::memory_order_relaxed));
    if (total == 0) return p;
    // Nearest rank: the value of the ceil(q * total)-th smallest sample.
    const auto at = [&](double q) {
        const auto rank = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::ceil(q * total)));
        std::uint64_t cumulative = 0;
        for (std::size_t i = 0; i < kBins; ++i) {
            cumulative += counts[i];
            if (cumulative >= rank) return i == kBins - 1 ? p.max_us : std::min(lower_edge_us(i), p.max_us);
        }
        return p.max_us;
    };
    p.p50_us = at(0.50);
    p.p90_us = at(0.90);
    p.p99_us = at(0.99);
    return p;
}

LatencyRecorder::LatencyRecorder() = default;

void LatencyRecorder::record(const FrameTimes& times) noexcept {
    add_difference(tracker_, times.tracked_us, times.dequeued_us);
    add_difference(software_, times.written_us, times.dequeued_us);
    add_difference(end_to_end_, times.written_us, times.mid_exposure_us);
}

LatencySummary LatencyRecorder::summary() const {
    return {tracker_.percentiles(), software_.percentiles(), end_to_end_.percentiles()};
}

void LatencyRecorder::reset() noexcept {
    tracker_.reset();
    software_.reset();
    end_to_end_.reset();
}

nlohmann::json LatencyRecorder::to_json() const {
    const LatencySummary s = summary();
    return {{"tracker_us", percentiles_json(s.tracker)},
            {"software_us", percentiles_json(s.software)},
            {"end_to_end_us", percentiles_json(s.end_to_end)}};
}

}  // namespace emask::firmware::daemon
