// LightRequestQueue: all_off() is never refused, jumps the queue and
// discards the applies queued before it.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>
#include <vector>

#include "daemon/light/light_requests.hpp"

namespace emask::firmware::daemon {
namespace {

namespace pm = protocol::modbus;
using Kind = LightRequest::Kind;
using std::chrono::microseconds;

pm::ChannelSettings at(std::uint16_t permille) {
    pm::ChannelSettings s;
    s.enabled = true;
    s.intensity_permille = permille;
    return s;
}

TEST(LightRequestQueue, AppliesComeOutInOrder) {
    LightRequestQueue q(4);
    ASSERT_TRUE(q.push_apply(1, pm::LightChannel::kCoax, at(100)));
    ASSERT_TRUE(q.push_apply(2, pm::LightChannel::kLine, at(200)));
    LightRequest r;
    ASSERT_TRUE(q.pop_for(r, microseconds(0)));
    EXPECT_EQ(r.kind, Kind::kApply);
    EXPECT_EQ(r.ticket, 1U);
    EXPECT_EQ(r.channel, pm::LightChannel::kCoax);
    EXPECT_EQ(r.settings, at(100));
    ASSERT_TRUE(q.pop_for(r, microseconds(0)));
    EXPECT_EQ(r.ticket, 2U);
    EXPECT_EQ(r.channel, pm::LightChannel::kLine);
    EXPECT_FALSE(q.pop_for(r, microseconds(0)));
}

TEST(LightRequestQueue, FullRefusesAppliesButNeverAllOff) {
    LightRequestQueue q(2);
    ASSERT_TRUE(q.push_apply(1, pm::LightChannel::kCoax, at(1)));
    ASSERT_TRUE(q.push_apply(2, pm::LightChannel::kCoax, at(2)));
    EXPECT_FALSE(q.push_apply(3, pm::LightChannel::kCoax, at(3)));
    EXPECT_EQ(q.queued_applies(), 2U);
    q.push_all_off(4);
    EXPECT_EQ(q.queued_applies(), 0U);
    LightRequest r;
    ASSERT_TRUE(q.pop_for(r, microseconds(0)));
    EXPECT_EQ(r.kind, Kind::kAllOff);
    EXPECT_EQ(r.all_off_tickets, (std::vector<std::uint64_t>{4}));
    EXPECT_EQ(r.discarded, (std::vector<std::uint64_t>{1, 2}));
}

TEST(LightRequestQueue, AllOffJumpsAheadOfLaterAppliesAndCoalesces) {
    LightRequestQueue q(4);
    ASSERT_TRUE(q.push_apply(1, pm::LightChannel::kCoax, at(1)));
    q.push_all_off(2);
    ASSERT_TRUE(q.push_apply(3, pm::LightChannel::kPhoto, at(3)));
    q.push_all_off(4);  // discards 3 as well
    ASSERT_TRUE(q.push_apply(5, pm::LightChannel::kLine, at(5)));
    LightRequest r;
    ASSERT_TRUE(q.pop_for(r, microseconds(0)));
    EXPECT_EQ(r.kind, Kind::kAllOff);
    EXPECT_EQ(r.all_off_tickets, (std::vector<std::uint64_t>{2, 4}));
    EXPECT_EQ(r.discarded, (std::vector<std::uint64_t>{1, 3}));
    ASSERT_TRUE(q.pop_for(r, microseconds(0)));
    EXPECT_EQ(r.kind, Kind::kApply);
    EXPECT_EQ(r.ticket, 5U);
    EXPECT_TRUE(r.all_off_tickets.empty());
    EXPECT_TRUE(r.discarded.empty());
    EXPECT_FALSE(q.pop_for(r, microseconds(0)));
}

TEST(LightRequestQueue, PopWaitsForAPushAndStopsOnClose) {
    LightRequestQueue q(1);
    LightRequest r;
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_FALSE(q.pop_for(r, microseconds(20'000)));
    const auto waited = std::chrono::steady_clock::now() - t0;
    EXPECT_GE(waited, std::chrono::milliseconds(19));
    EXPECT_LE(waited, std::chrono::milliseconds(200));

    std::thread pusher([&] {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        q.push_all_off(7);
    });
    EXPECT_TRUE(q.pop_for(r, microseconds(2'000'000)));
    pusher.join();
    EXPECT_EQ(r.ticket, 7U);

    q.close();
    EXPECT_FALSE(q.push_apply(8, pm::LightChannel::kCoax, at(1)));
    EXPECT_FALSE(q.pop_for(r, microseconds(2'000'000))) << "closed: returns at once";
}

}  // namespace
}  // namespace emask::firmware::daemon
