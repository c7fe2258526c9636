// HidService when the host stops reading or goes away: reports are dropped
// and counted, the thread does not spin, and it recovers by itself.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "hid_service_test_support.hpp"

namespace emask::firmware::daemon::testing {
namespace {

using namespace std::chrono_literals;

TEST(HidServiceLink, FramesAreDroppedAndCountedWhenTheHostStopsReading) {
    HidServiceOptions options;
    options.status_period = 10s;
    options.send_timeout_ms = 5;
    std::atomic<int> hooks{0};
    options.frame_written = [&](const FrameTimes&) { hooks.fetch_add(1); };
    ServiceOnFakeHost t(options);
    ASSERT_TRUE(t.host->wait_for_sent([](const auto& sent) { return sent.size() >= 1; }));
    t.host->set_mode(FakeHost::Mode::kNotReading);
    for (std::uint32_t seq = 0; seq < 6; ++seq)
        ASSERT_TRUE(t.service->post_frame(frame_header(seq), spots(1), 0, 0));
    ASSERT_TRUE(eventually([&] { return t.service->stats().frame_reports_not_delivered >= 6; }));
    std::this_thread::sleep_for(20ms);
    HidServiceStats s = t.service->stats();
    EXPECT_EQ(s.frame_reports_not_delivered, 6U);
    EXPECT_EQ(s.frame_reports_sent, 0U);
    EXPECT_EQ(s.frames_written, 0U);
    EXPECT_EQ(hooks.load(), 0);
    EXPECT_GE(s.undelivered(), 6U);
    EXPECT_EQ(t.service->link_state(), drivers::HidLinkState::kUp);  // still there, just not reading

    // The host reads again: frames flow again.
    t.host->set_mode(FakeHost::Mode::kReading);
    ASSERT_TRUE(t.service->post_frame(frame_header(100), spots(1), 0, 0));
    ASSERT_TRUE(eventually([&] { return hooks.load() == 1; }));
    EXPECT_EQ(t.service->stats().frame_reports_sent, 1U);
}

TEST(HidServiceLink, TheRestOfAFrameIsDroppedAfterAPartIsLost) {
    HidServiceOptions options;
    options.status_period = 10s;
    options.send_timeout_ms = 2;
    ServiceOnFakeHost t(options);
    ASSERT_TRUE(t.host->wait_for_sent([](const auto& sent) { return sent.size() >= 1; }));
    const int calls_before = t.host->send_calls();
    t.host->fail_next_sends(1);
    ASSERT_TRUE(t.service->post_frame(frame_header(1), spots(5), 0, 0));  // 3 parts
    ASSERT_TRUE(eventually([&] { return t.service->stats().frame_reports_not_delivered == 3; }));
    EXPECT_EQ(t.host->send_calls() - calls_before, 1);  // parts 2 and 3 were not even tried
    EXPECT_EQ(t.service->stats().frame_reports_sent, 0U);
    // The next frame is not affected.
    ASSERT_TRUE(t.service->post_frame(frame_header(2), spots(5), 0, 0));
    ASSERT_TRUE(eventually([&] { return t.service->stats().frame_reports_sent == 3; }));
}

TEST(HidServiceLink, RecoversAfterADisconnectWithoutSpinning) {
    HidServiceOptions options;  // status_period 50 ms
    std::atomic<int> hooks{0};
    options.frame_written = [&](const FrameTimes&) { hooks.fetch_add(1); };
    ServiceOnFakeHost t(options);
    ASSERT_TRUE(t.host->wait_for_sent([](const auto& sent) { return sent.size() >= 1; }));

    t.host->set_mode(FakeHost::Mode::kDisconnected);
    ASSERT_TRUE(eventually([&] { return t.service->link_state() == drivers::HidLinkState::kNoPeer; }));
    const int sends_before = t.host->send_calls();
    const int receives_before = t.host->receive_calls();
    const auto window_start = Clock::now();
    std::uint32_t posted = 0;
    while (Clock::now() - window_start < 300ms) {
        if (t.service->post_frame(frame_header(posted), spots(3), 0, 0)) ++posted;
        std::this_thread::sleep_for(2ms);
    }
    const int sends = t.host->send_calls() - sends_before;
    const int receives = t.host->receive_calls() - receives_before;
    // Status probes every 50 ms and a look for commands every ~20 ms: a few
    // dozen calls in 300 ms, not thousands.
    EXPECT_GE(sends, 3);
    EXPECT_LE(sends, 12);
    EXPECT_GE(receives, 5);
    EXPECT_LE(receives, 40);
    EXPECT_GE(posted, 20U);  // frames kept coming (the test thread sleeps 2 ms between them)
    ASSERT_TRUE(eventually([&] { return t.service->stats().frame_reports_not_delivered == 2U * posted; }));
    EXPECT_EQ(hooks.load(), 0);

    t.host->set_mode(FakeHost::Mode::kReading);
    ASSERT_TRUE(eventually([&] { return t.service->link_state() == drivers::HidLinkState::kUp; }));
    ASSERT_TRUE(t.service->post_frame(frame_header(1000), spots(3), 0, 0));
    ASSERT_TRUE(eventually([&] { return hooks.load() == 1; }));
    const HidServiceStats s = t.service->stats();
    EXPECT_EQ(s.link_changes, 2U);  // up -> no-peer -> up
    EXPECT_EQ(s.link, drivers::HidLinkState::kUp);
    EXPECT_EQ(s.frame_reports_sent, 2U);
    EXPECT_GE(s.status_not_delivered, 3U);
}

TEST(HidServiceLink, RepliesAreDroppedAfterTheirTriesWhileTheHostIsAway) {
    HidServiceOptions options;
    options.status_period = 10s;
    ServiceOnFakeHost t(options);
    ASSERT_TRUE(t.host->wait_for_sent([](const auto& sent) { return sent.size() >= 1; }));
    t.host->set_mode(FakeHost::Mode::kDisconnected);
    hid::Reply reply;
    reply.request_id = 4;
    reply.opcode = hid::Opcode::kStop;
    const auto posted = Clock::now();
    ASSERT_TRUE(t.service->post_reply(reply));
    ASSERT_TRUE(eventually([&] { return t.service->stats().replies_not_delivered == 1; }));
    EXPECT_GE(Clock::now() - posted, 90ms);
    EXPECT_LE(Clock::now() - posted, 500ms);
}

TEST(HidServiceLink, StopsPromptlyWhileTheHostIsAway) {
    auto t =
        std::make_unique<ServiceOnFakeHost>(HidServiceOptions{}, hid::ReportSize::kFullSpeed,
                                            [](FakeHost& h) { h.set_mode(FakeHost::Mode::kNotReading); });
    std::this_thread::sleep_for(30ms);
    const auto begin = Clock::now();
    t->service.reset();
    EXPECT_LE(Clock::now() - begin, 200ms);
}

}  // namespace
}  // namespace emask::firmware::daemon::testing
