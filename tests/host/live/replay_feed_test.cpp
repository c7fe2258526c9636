// The replay feed plays every frame of a tracks file in order through the
// warp stage, paced or as fast as it can, and ends.
#include <gtest/gtest.h>

#include <chrono>
#include <mutex>
#include <thread>

#include "emask/drivers/clock.hpp"
#include "live/replay_feed.hpp"
#include "live_fixture.hpp"

namespace emask::host::live {
namespace {

constexpr const char* kTracks =
    "frame,id,x,y,state,intensity\n"
    "0,1,100,100,tracked,10\n"
    "1,1,101,100,tracked,10\n"
    "2,1,102,100,lost,10\n"
    "5,1,104,101,reacquired,10\n"
    "6,1,105,101,tracked,10\n";

warp::Tracks tracks() {
    auto t = warp::parse_tracks(kTracks, "tracks.csv");
    if (!t) throw std::runtime_error(t.error().message());
    return *t;
}

bool wait_until_ended(const LiveFeed& feed, std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (feed.running() && std::chrono::steady_clock::now() < end)
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    return !feed.running();
}

TEST(ReplayFeed, PlaysEveryFrameInOrderAndEnds) {
    std::mutex m;
    std::vector<std::uint32_t> seen;
    std::vector<WarpStepResult> results;
    ReplayOptions o;
    o.fps = 0;  // as fast as it can
    o.on_step = [&](std::uint32_t seq, WarpStepResult r) {
        const std::lock_guard<std::mutex> lock(m);
        seen.push_back(seq);
        results.push_back(r);
    };
    ReplayFeed feed(warp::test::synthetic_model(), test::one_kernel_map(), "map.toml", tracks(), "tracks.csv",
                    o);
    ASSERT_TRUE(wait_until_ended(feed, std::chrono::seconds(20)));
    EXPECT_EQ(feed.error(), "");
    EXPECT_EQ(feed.frames_played(), 5U);
    const std::lock_guard<std::mutex> lock(m);
    EXPECT_EQ(seen, (std::vector<std::uint32_t>{0, 1, 2, 5, 6}));
    for (const WarpStepResult r : results) EXPECT_EQ(r, WarpStepResult::kWarped);
    FeedSnapshot snap;
    ASSERT_TRUE(feed.latest(snap));
    EXPECT_EQ(snap.frame_seq, 6U);
    EXPECT_EQ(snap.version, 5U);
    EXPECT_EQ(snap.stats.source, "tracks.csv");
    EXPECT_EQ(snap.camera_width_px, 106);  // the largest x + 1, rounded up
}

TEST(ReplayFeed, PacesFramesByTheirNumbers) {
    ReplayOptions o;
    o.fps = 50;  // frames 0, 1, 2, 5, 6: due 0, 20, 40, 100, 120 ms after the replay starts
    std::vector<std::int64_t> at;
    std::mutex m;
    o.on_step = [&](std::uint32_t, WarpStepResult) {
        const std::lock_guard<std::mutex> lock(m);
        at.push_back(static_cast<std::int64_t>(drivers::monotonic_now_us()));
    };
    // The replay's clock starts in the constructor; a step is paced against
    // it, not against the step before (frame 0 builds the warper, which may
    // take long on a loaded machine: the later frames must not wait for that).
    const auto before_us = static_cast<std::int64_t>(drivers::monotonic_now_us());
    ReplayFeed feed(warp::test::synthetic_model(), test::one_kernel_map(), "map.toml", tracks(), "tracks.csv",
                    o);
    ASSERT_TRUE(wait_until_ended(feed, std::chrono::seconds(20)));
    const std::lock_guard<std::mutex> lock(m);
    ASSERT_EQ(at.size(), 5U);
    const std::int64_t due_ms[] = {0, 20, 40, 100, 120};
    for (std::size_t k = 0; k < at.size(); ++k) {
        const double after_ms = static_cast<double>(at[k] - before_us) / 1000.0;
        EXPECT_GE(after_ms, static_cast<double>(due_ms[k]) - 0.5)
            << "frame " << k << " early";  // never early
        EXPECT_LE(after_ms, static_cast<double>(due_ms[k]) + 400.0) << "frame " << k << " far too late";
    }
}

TEST(ReplayFeed, StopEndsALoopingReplay) {
    ReplayOptions o;
    o.fps = 200;
    o.loop = true;
    ReplayFeed feed(warp::test::synthetic_model(), test::one_kernel_map(), "map.toml", tracks(), "tracks.csv",
                    o);
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    EXPECT_TRUE(feed.running());
    feed.stop();
    ASSERT_TRUE(wait_until_ended(feed, std::chrono::seconds(5)));
    EXPECT_GT(feed.frames_played(), 5U);  // it went round at least once
}

TEST(ReplayFeed, OpenNamesTheFileThatFails) {
    auto feed = ReplayFeed::open("/nonexistent/model", "", "/nonexistent/map.toml", "/nonexistent/t.csv", {});
    ASSERT_FALSE(feed);
    EXPECT_NE(feed.status().message().find("/nonexistent/model"), std::string::npos)
        << feed.status().message();
}

}  // namespace
}  // namespace emask::host::live
