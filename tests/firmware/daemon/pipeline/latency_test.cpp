#include "daemon/pipeline/latency.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <thread>
#include <vector>

namespace emask::firmware::daemon {
namespace {

constexpr drivers::MonotonicUs kBase = 1'000'000'000;  // any plausible CLOCK_MONOTONIC time

FrameTimes times(std::uint64_t tracker_us, std::uint64_t software_us, std::uint64_t exposure_to_dequeue_us) {
    FrameTimes t;
    t.mid_exposure_us = kBase;
    t.dequeued_us = kBase + exposure_to_dequeue_us;
    t.tracked_us = t.dequeued_us + tracker_us;
    t.written_us = t.dequeued_us + software_us;
    return t;
}

// Nearest-rank percentile of the true samples.
double truth(std::vector<std::uint64_t> v, double q) {
    std::sort(v.begin(), v.end());
    const auto rank = static_cast<std::size_t>(std::ceil(q * v.size()));
    return static_cast<double>(v[std::max<std::size_t>(rank, 1) - 1]);
}

TEST(PipelineLatencyHistogram, BinsAre1UsTo10MsThen100UsTo1SThenOverflow) {
    EXPECT_EQ(LatencyHistogram::bin_of(0), 0u);
    EXPECT_EQ(LatencyHistogram::bin_of(9'999), 9'999u);
    EXPECT_EQ(LatencyHistogram::bin_of(10'000), 10'000u);
    EXPECT_EQ(LatencyHistogram::bin_of(10'099), 10'000u);
    EXPECT_EQ(LatencyHistogram::bin_of(10'100), 10'001u);
    EXPECT_EQ(LatencyHistogram::bin_of(999'999), LatencyHistogram::kBins - 2);
    EXPECT_EQ(LatencyHistogram::bin_of(1'000'000), LatencyHistogram::kBins - 1);
    EXPECT_EQ(LatencyHistogram::lower_edge_us(10'001), 10'100.0);
}

TEST(PipelineLatencyRecorder, FineRangePercentilesAreExactForWholeMicroseconds) {
    LatencyRecorder r;
    std::vector<std::uint64_t> samples;
    for (std::uint64_t i = 0; i < 1000; ++i)
        samples.push_back(100 + (i * 7919) % 1000);  // 100..1099, shuffled
    for (std::uint64_t s : samples) r.record(times(s / 2, s, 3000));
    const LatencySummary sum = r.summary();
    EXPECT_EQ(sum.software.count, 1000u);
    EXPECT_EQ(sum.software.p50_us, truth(samples, 0.50));
    EXPECT_EQ(sum.software.p90_us, truth(samples, 0.90));
    EXPECT_EQ(sum.software.p99_us, truth(samples, 0.99));
    EXPECT_EQ(sum.software.max_us, 1099.0);
    EXPECT_EQ(sum.software.p50_us, 599.0);  // the known distribution, written out
    // end to end adds the 3 ms from mid-exposure to dequeue.
    EXPECT_EQ(sum.end_to_end.p50_us, 3599.0);
    EXPECT_EQ(sum.tracker.max_us, 549.0);
}

TEST(PipelineLatencyRecorder, CoarseRangePercentilesAreWithinOneBinBelowTheTruth) {
    LatencyRecorder r;
    std::vector<std::uint64_t> samples;
    for (std::uint64_t i = 0; i < 2000; ++i) samples.push_back(12'000 + (i * 104'729) % 400'000 + i % 97);
    for (std::uint64_t s : samples) r.record(times(1, s, 0 + 1));
    const LatencyPercentiles p = r.summary().software;
    for (auto [got, q] : {std::pair{p.p50_us, 0.5}, {p.p90_us, 0.9}, {p.p99_us, 0.99}}) {
        const double t = truth(samples, q);
        EXPECT_LE(got, t) << q;
        EXPECT_GT(got, t - 100.0) << q;
    }
    EXPECT_EQ(p.max_us, static_cast<double>(*std::max_element(samples.begin(), samples.end())));
}

TEST(PipelineLatencyRecorder, OverflowReportsTheExactMaximumAndBadStampsAreCountedInvalid) {
    LatencyRecorder r;
    r.record(times(10, 20, 30));
    r.record(times(10, 2'500'000, 30));  // 2.5 s: overflow bin
    FrameTimes backwards = times(10, 20, 30);
    backwards.written_us = backwards.dequeued_us - 5;  // out of order
    r.record(backwards);
    const LatencySummary s = r.summary();
    EXPECT_EQ(s.software.count, 2u);
    EXPECT_EQ(s.software.invalid, 1u);
    EXPECT_EQ(s.software.max_us, 2'500'000.0);
    EXPECT_EQ(s.software.p99_us, 2'500'000.0);
    EXPECT_EQ(s.software.p50_us, 20.0);
    EXPECT_EQ(s.tracker.count, 3u);
    EXPECT_EQ(s.end_to_end.invalid, 0u);
    EXPECT_EQ(s.end_to_end.count, 3u);
}

TEST(PipelineLatencyRecorder, ConcurrentRecordsAreAllCountedAndResetClears) {
    LatencyRecorder r;
    auto work = [&r] {
        for (int i = 0; i < 20'000; ++i) r.record(times(5, 100 + i % 50, 10));
    };
    std::thread a(work), b(work);
    a.join();
    b.join();
    EXPECT_EQ(r.summary().software.count, 40'000u);
    EXPECT_EQ(r.summary().software.max_us, 149.0);
    r.reset();
    const LatencySummary s = r.summary();
    EXPECT_EQ(s.software.count, 0u);
    EXPECT_EQ(s.software.max_us, 0.0);
    EXPECT_EQ(s.software.p99_us, 0.0);
}

TEST(PipelineLatencyRecorder, JsonNamesEveryPercentile) {
    LatencyRecorder r;
    r.record(times(40, 900, 8000));
    const nlohmann::json j = r.to_json();
    ASSERT_TRUE(j.contains("software_us"));
    ASSERT_TRUE(j.contains("tracker_us"));
    ASSERT_TRUE(j.contains("end_to_end_us"));
    EXPECT_EQ(j["software_us"]["count"], 1);
    EXPECT_EQ(j["software_us"]["p50"], 900.0);
    EXPECT_EQ(j["software_us"]["p99"], 900.0);
    EXPECT_EQ(j["tracker_us"]["max"], 40.0);
    EXPECT_EQ(j["end_to_end_us"]["p90"], 8900.0);
    EXPECT_EQ(j["end_to_end_us"]["invalid"], 0);
}

}  // namespace
}  // namespace emask::firmware::daemon
