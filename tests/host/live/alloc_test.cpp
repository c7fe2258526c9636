// After the neutral frame the warp stage and the snapshot hand-over allocate
// nothing per frame: this binary replaces the global operator new and counts.
#include <atomic>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "live/warp_stage.hpp"
#include "live_fixture.hpp"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
    g_allocations.fetch_add(1, std::memory_order_relaxed);
    if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
    throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace emask::host::live {
namespace {

TEST(LiveAllocations, CounterSeesAnAllocation) {
    const long before = g_allocations.load();
    auto* v = new std::vector<int>(10);
    const long after = g_allocations.load();
    delete v;
    EXPECT_GE(after - before, 2);
    EXPECT_LE(after - before, 4);
}

TEST(LiveAllocations, StepsAndReadsAfterWarmUpAllocateNothing) {
    WarpStage stage(warp::test::synthetic_model(), test::one_kernel_map(), "map.toml", 64);
    std::vector<render::TrackSample> spots(1);
    spots[0].id = 1;
    FeedStats stats;
    stats.device_state = "tracking";
    FeedSnapshot out;
    auto step = [&](std::uint32_t seq) {
        spots[0].x_px = 100 + (seq % 7);
        spots[0].y_px = 100 - (seq % 5);
        WarpFrame f;
        f.frame_seq = seq;
        f.spots = spots;
        f.stats = &stats;
        stage.step(f);
        stage.latest(out);
    };
    for (std::uint32_t seq = 0; seq < 6; ++seq) step(seq);  // every slot has seen the mesh
    const long before = g_allocations.load();
    for (std::uint32_t seq = 6; seq < 60; ++seq) step(seq);
    EXPECT_EQ(g_allocations.load() - before, 0);
    EXPECT_EQ(out.frame_seq, 59U);
}

}  // namespace
}  // namespace emask::host::live
