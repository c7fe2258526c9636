// The production DeviceClient and pull_session against the real emaskd on
// emask-sim (Appliance): info/status, a refusal's text, the frame handler
// over a short tracking run, and pulling that session twice (the second pull
// fetches nothing).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "appliance.hpp"
#include "device/device_client.hpp"
#include "device/session_pull.hpp"
#include "emask/protocol/crc32.hpp"

namespace emask::host::device {
namespace {

using namespace std::chrono_literals;
namespace ph = protocol::hid;
namespace fs = std::filesystem;
using firmware::daemon::testing::Appliance;

TEST(DeviceClientHil, TracksThenPullsTheSessionFromEmaskd) {
    auto app = Appliance::start({});
    ASSERT_TRUE(app) << app.status().message();
    DeviceClient& c = *(*app)->client;
    EXPECT_EQ(c.url().rfind("hidsock:", 0), 0U);

    auto info = c.info();
    ASSERT_TRUE(info) << info.status().message();
    EXPECT_EQ(info->board_name.view(), "sim");
    auto st = c.status();
    ASSERT_TRUE(st) << st.status().message();
    EXPECT_EQ(st->state, ph::DaemonState::kIdle);

    ph::StartTracking track;
    track.frame_rate_hz = 60;
    track.exposure_us = 2000;
    track.spot_size_q4_px = 6 * 16;
    track.max_spots = 64;
    std::uint64_t frames = 0;
    std::uint64_t max_spots = 0;
    c.on_frame([&](const FrameView& f) {
        ++frames;
        max_spots = std::max<std::uint64_t>(max_spots, f.spots.size());
    });
    const std::uint32_t dropped_before = st->dropped_frame_count;
    auto started = c.command_ok(track);
    ASSERT_TRUE(started) << started.status().message();
    auto tracking = c.wait_status(
        [](const ph::Status& s) { return s.state == ph::DaemonState::kTracking && s.session_id != 0; }, 20s);
    ASSERT_TRUE(tracking) << tracking.status().message() << "\n" << (*app)->diagnostics();
    const std::uint32_t session = tracking->session_id;
    ASSERT_NE(session, 0U);

    // A second start is refused, and the message says why.
    auto again = c.command_ok(track);
    ASSERT_FALSE(again);
    EXPECT_EQ(again.status().code(), StatusCode::kUnsupported);
    EXPECT_NE(again.status().message().find("start-tracking"), std::string::npos) << again.status().message();
    EXPECT_NE(again.status().message().find("bad-state"), std::string::npos) << again.status().message();

    c.pump(2s);
    auto stop = c.command_ok(ph::Stop{});
    ASSERT_TRUE(stop) << stop.status().message();
    auto idle = c.wait_status([](const ph::Status& s) { return s.state == ph::DaemonState::kIdle; }, 20s);
    ASSERT_TRUE(idle) << idle.status().message();
    // 2 s at 60 Hz: every camera frame in the span was either presented or
    // skipped (the loaded simulator drops some: counted by the device too).
    EXPECT_GE(frames, 10U);
    EXPECT_GE(frames + c.counters().frames_skipped, 80U);
    EXPECT_LE(frames + c.counters().frames_skipped, 200U);
    EXPECT_GE(max_spots, 1U);
    EXPECT_LE(max_spots, 64U);
    EXPECT_EQ(c.counters().frames_incomplete, 0U);
    // frame_seq gaps are frames the (loaded) simulator's camera skipped: each
    // is in the device's own dropped count, none was lost on the link.
    ASSERT_TRUE(c.last_status());
    const std::uint64_t device_dropped = c.last_status()->dropped_frame_count - dropped_before;
    std::printf("frames %llu, frame_seq gaps %llu (%llu frames), device dropped %llu\n",
                static_cast<unsigned long long>(frames),
                static_cast<unsigned long long>(c.counters().frame_seq_gaps),
                static_cast<unsigned long long>(c.counters().frames_skipped),
                static_cast<unsigned long long>(device_dropped));
    EXPECT_LE(c.counters().frames_skipped, device_dropped);
    EXPECT_LE(c.counters().frame_seq_gaps, c.counters().frames_skipped);

    const fs::path dir = fs::temp_directory_path() / ("emask-hil-pull-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    // The session is committed a moment after Idle: wait until it is listed complete.
    bool listed_complete = false;
    for (int i = 0; i < 50 && !listed_complete; ++i) {
        auto sessions = c.list_sessions();
        ASSERT_TRUE(sessions) << sessions.status().message();
        for (const ph::SessionEntry& e : *sessions) listed_complete |= e.session_id == session && e.complete;
        if (!listed_complete) c.pump(200ms);
    }
    ASSERT_TRUE(listed_complete) << "session " << session << " never listed complete";
    auto pulled = pull_session(c, session, dir.string());
    ASSERT_TRUE(pulled) << pulled.status().message();
    EXPECT_TRUE(pulled->complete);
    EXPECT_EQ(pulled->kind, "track");
    EXPECT_TRUE(fs::exists(dir / "metadata.json"));
    ASSERT_TRUE(fs::exists(dir / "tracks.csv"));
    EXPECT_GT(fs::file_size(dir / "tracks.csv"), 100U);
    for (const PulledFile& f : pulled->files) {
        EXPECT_TRUE(f.fetched) << f.name;
        std::ifstream in(dir / f.name, std::ios::binary);
        const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                              std::istreambuf_iterator<char>());
        EXPECT_EQ(bytes.size(), f.bytes) << f.name;
        EXPECT_EQ(protocol::crc32(bytes), f.crc32) << f.name;
    }

    auto second = pull_session(c, session, dir.string());
    ASSERT_TRUE(second) << second.status().message();
    for (const PulledFile& f : second->files)
        if (f.name != "metadata.json") {
            EXPECT_FALSE(f.fetched) << f.name << " was fetched again";
        }
    fs::remove_all(dir);
}

}  // namespace
}  // namespace emask::host::device
