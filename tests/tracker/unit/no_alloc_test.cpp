// The real-time contract: after construction, reserve() and a warm-up frame,
// track() and detect_and_seed() allocate nothing. Global operator new is
// replaced in this executable by a counting one.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "emask/tracker/tracker.hpp"
#include "synthetic.hpp"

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

namespace emask::tracker::unit {
namespace {

TEST(NoAllocation, TrackAndDetectAllocateNothingInSteadyState) {
    // Frames rendered up front: spots move, one blinks (lost, then reacquired),
    // and two frames are black.
    std::vector<Image<std::uint8_t>> frames;
    std::vector<Image<std::uint16_t>> frames16;
    for (int f = 0; f < 12; ++f) {
        std::vector<SpotSpec> s = {{20 + 0.7 * f, 20, 1.5, 180}, {60, 30 + 0.4 * f, 1.5, 160}};
        if (f % 5 != 3) s.push_back({40, 60, 1.5, 170});
        frames.push_back(
            render<std::uint8_t>(96, 80, f == 9 ? std::vector<SpotSpec>{} : s, {8, 0, 0, 1, 1u + f}));
        frames16.push_back(render<std::uint16_t>(96, 80, s, {100, 0, 0, 4, 50u + f}));
    }
    TrackerConfig cfg;
    cfg.max_spots = 8;
    Tracker t(cfg);
    t.reserve(96, 80);
    const Seed seeds[] = {{1, 20, 20}, {2, 60, 30}, {3, 40, 60}};
    ASSERT_EQ(t.set_seeds(seeds), TrackerError::kNone);
    t.track(frames[0].view());  // warm-up

    const long before = g_allocations.load();
    std::size_t found = 0;
    for (int round = 0; round < 3; ++round) {
        for (const auto& f : frames) {
            for (const Spot& s : t.track(f.view())) found += s.state != SpotState::kLost;
        }
        for (const auto& f : frames16) t.track(f.view());
        t.track(Gray8View{});
        EXPECT_EQ(t.detect_and_seed(frames[1].view()), 3u);
        EXPECT_EQ(t.detect_and_seed(frames16[1].view()), 3u);
    }
    EXPECT_EQ(g_allocations.load(), before);
    EXPECT_GT(found, 50u);  // the loop really tracked
}

TEST(NoAllocation, TheCounterSeesAllocations) {
    const long before = g_allocations.load();
    auto* p = new int(3);
    EXPECT_EQ(g_allocations.load(), before + 1);
    delete p;
}

}  // namespace
}  // namespace emask::tracker::unit
