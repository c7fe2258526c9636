// The real-time contract: after construction, begin() and a warm-up frame,
// the per-frame calls allocate nothing. Global operator new is replaced in
// this executable by a counting one (it counts for the other tests too, which
// do not look at it).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "daemon/pipeline/latency.hpp"
#include "daemon/pipeline/scan_pipeline.hpp"
#include "daemon/pipeline/tracking_pipeline.hpp"
#include "pipeline_fixtures.hpp"

namespace {
std::atomic<long> g_allocations{0};
}

void* operator new(std::size_t n) {
    g_allocations.fetch_add(1, std::memory_order_relaxed);
    if (void* p = std::malloc(n ? n : 1)) return p;
    throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace emask::firmware::daemon {
namespace {

std::vector<test::TestImage> tracking_frames() {
    std::vector<test::TestImage> frames;
    for (int f = 0; f < 10; ++f) {
        std::vector<test::Dot> dots = {{30 + 0.4 * f, 20, 200}, {80, 40 + 0.3 * f, 180}};
        if (f != 5) dots.push_back({50, 70, 170});  // a blink: lost, then reacquired
        frames.push_back(test::dot_frame(128, 96, dots));
    }
    return frames;
}

TEST(PipelineNoAllocation, TrackingOnFrameAllocatesNothingInSteadyState) {
    const std::vector<test::TestImage> frames = tracking_frames();
    const test::TestImage empty = test::dot_frame(128, 96, {});
    TrackingPipelineConfig cfg;
    cfg.tracker.max_spots = 8;
    cfg.max_width_px = 128;
    cfg.max_height_px = 96;
    TrackingPipeline p(cfg);
    test::CountingFrameSink sink;
    test::CountingRecordSink records;
    protocol::hid::StartTracking request;
    request.max_spots = 8;
    const std::vector<tracker::Seed> seeds = {{1, 30, 20}, {2, 80, 40}, {3, 50, 70}};
    ASSERT_EQ(p.begin(request, seeds, records), "");
    drivers::FrameMeta meta;
    p.on_frame(frames[0].view(), meta, 1, sink, records);  // warm-up

    const long before = g_allocations.load();
    for (int round = 0; round < 3; ++round) {
        for (const test::TestImage& f : frames) {
            ++meta.sequence;
            p.on_frame(f.view(), meta, 1, sink, records);
        }
        // Back to detection: empty frames, then spots found again.
        const std::string error = p.reseed({});
        p.on_frame(empty.view(), meta, 1, sink, records);
        p.on_frame(frames[0].view(), meta, 1, sink, records);
    }
    const long during = g_allocations.load() - before;
    EXPECT_EQ(during, 0);
    EXPECT_EQ(p.counters().frames_posted, 1u + 3u * 12u);
    EXPECT_GT(p.counters().spots_reacquired_events, 0u);
    EXPECT_EQ(p.counters().detections, 6u);
    EXPECT_GT(sink.spots_total, 3u * 10u * 2u);
}

TEST(PipelineNoAllocation, ScanOnFrameAndLatencyRecordAllocateNothing) {
    ScanPipelineConfig cfg;
    cfg.geometry.columns_per_turn = 720;
    cfg.geometry.width_px = 64;
    cfg.geometry.rows = 48;
    cfg.geometry.slit_x_px = 31.5;
    cfg.geometry.slit_width_px = 3;
    cfg.max_frames = 2000;
    ScanPipeline p(cfg);
    ASSERT_TRUE(p.ok());
    p.begin();
    const test::TestImage img = test::flat_frame(64, 48, 77);
    LatencyRecorder latency;
    drivers::AngleAt a;
    a.error = drivers::AngleError::kOk;
    drivers::FrameMeta meta;

    const long before = g_allocations.load();
    for (int i = 0; i < 1000; ++i) {
        a.angle_deg = i * 0.4;
        a.error = i % 100 == 7 ? drivers::AngleError::kGap : drivers::AngleError::kOk;
        ++meta.sequence;
        p.on_frame(img.view(), meta, a);
        latency.record(
            {static_cast<std::uint32_t>(i), 1000, 2000, 2100, 2500 + static_cast<std::uint64_t>(i)});
    }
    const long during = g_allocations.load() - before;
    EXPECT_EQ(during, 0);
    EXPECT_EQ(p.counters().angle_errors, 10u);
    EXPECT_TRUE(p.complete());
}

}  // namespace
}  // namespace emask::firmware::daemon
