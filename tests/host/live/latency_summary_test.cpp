// Nearest-rank percentiles, the running histogram, and live-summary.json's keys.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "live/latency_stats.hpp"
#include "live/live_summary.hpp"

namespace emask::host::live {
namespace {

TEST(LatencyStats, NearestRankOnKnownSets) {
    std::vector<double> hundred;
    for (int i = 100; i >= 1; --i) hundred.push_back(i);  // unsorted on purpose
    const LatencySummary s = summarize_latencies(hundred);
    EXPECT_EQ(s.samples, 100U);
    EXPECT_DOUBLE_EQ(s.p50_us, 50);
    EXPECT_DOUBLE_EQ(s.p99_us, 99);
    EXPECT_DOUBLE_EQ(s.max_us, 100);
    const std::vector<double> ten{1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
    EXPECT_DOUBLE_EQ(nearest_rank(ten, 50), 5);
    EXPECT_DOUBLE_EQ(nearest_rank(ten, 99), 10);  // rank ceil(9.9) = 10
    EXPECT_DOUBLE_EQ(nearest_rank(ten, 10), 1);
    EXPECT_DOUBLE_EQ(nearest_rank(ten, 11), 2);
    EXPECT_DOUBLE_EQ(nearest_rank({}, 50), 0);
    std::vector<double> none;
    EXPECT_EQ(summarize_latencies(none).samples, 0U);
    EXPECT_DOUBLE_EQ(summarize_latencies(none).p99_us, 0);
}

TEST(LatencyStats, HistogramIsWithinOneBinAboveTheExactFigure) {
    LatencyHistogram h;
    std::vector<double> all;
    for (int i = 0; i < 2000; ++i) {
        const double v = 300.0 + (i * 7919 % 2000) * 1.37;  // 300 .. 3040 µs, shuffled
        h.add(v);
        all.push_back(v);
    }
    h.add(2e6);  // beyond the last bin: max stays exact
    all.push_back(2e6);
    const LatencySummary exact = summarize_latencies(all);
    const LatencySummary approx = h.summary();
    EXPECT_EQ(approx.samples, 2001U);
    EXPECT_GE(approx.p50_us, exact.p50_us);
    EXPECT_LE(approx.p50_us, exact.p50_us + LatencyHistogram::kBinUs);
    EXPECT_GE(approx.p99_us, exact.p99_us);
    EXPECT_LE(approx.p99_us, exact.p99_us + LatencyHistogram::kBinUs);
    EXPECT_DOUBLE_EQ(approx.max_us, 2e6);
}

TEST(LiveSummary, HasExactlyTheContractsKeys) {
    LiveSummary s;
    s.frames = 300;
    s.frames_skipped = 2;
    s.frame_seq_gaps = 1;
    s.rate_hz = 60.0;
    s.session_id = 7;
    s.session_complete = true;
    s.exposure_to_warped = LatencySummary{800, 1500, 2100, 300};
    s.device = "hidsock:/tmp/x/hid.sock";
    const auto j = nlohmann::json::parse(format_summary(s));
    std::vector<std::string> keys;
    for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
    std::sort(keys.begin(), keys.end());
    EXPECT_EQ(keys, (std::vector<std::string>{"device", "device_dropped", "duration_s", "frame_seq_gaps",
                                              "frames", "frames_before_spots", "frames_incomplete",
                                              "frames_recorded", "frames_skipped", "latency", "rate_hz",
                                              "session_complete", "session_id", "spots_max", "undelivered"}));
    for (const char* k : {"exposure_to_received", "exposure_to_warped", "received_to_warped"}) {
        ASSERT_TRUE(j["latency"].contains(k)) << k;
        for (const char* f : {"p50_us", "p99_us", "max_us", "samples"})
            EXPECT_TRUE(j["latency"][k].contains(f)) << k << "." << f;
    }
    EXPECT_EQ(j["frames"], 300);
    EXPECT_EQ(j["session_complete"], true);
    EXPECT_DOUBLE_EQ(j["latency"]["exposure_to_warped"]["p99_us"].get<double>(), 1500);
    EXPECT_EQ(j["latency"]["exposure_to_warped"]["samples"], 300);
    EXPECT_EQ(j["device"], "hidsock:/tmp/x/hid.sock");
}

}  // namespace
}  // namespace emask::host::live
