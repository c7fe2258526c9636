// HidService, host to device: commands reach the control loop, and the
// service answers itself what the control loop must never see.
#include <gtest/gtest.h>
#include <poll.h>

#include "hid_service_test_support.hpp"

namespace emask::firmware::daemon::testing {
namespace {

std::vector<std::uint8_t> report64(std::initializer_list<std::uint8_t> head) {
    std::vector<std::uint8_t> r(64, 0);
    std::copy(head.begin(), head.end(), r.begin());
    return r;
}

// The first Reply the host got, as raw bytes.
std::vector<std::uint8_t> first_reply(FakeHost& host) {
    EXPECT_TRUE(
        host.wait_for_sent([](const auto& sent) { return count_id(sent, hid::ReportId::kReply) >= 1; }));
    const auto replies = only(host.sent(), hid::ReportId::kReply);
    return replies.empty() ? std::vector<std::uint8_t>{} : replies.front().bytes;
}

TEST(HidServiceCommands, ValidCommandIsQueuedAndCommandFdBecomesReadable) {
    ServiceOnFakeHost t;
    ASSERT_NE(t.service, nullptr);
    t.host->push_report(command_report({0x0102, hid::GetInfo{}}));
    pollfd p{t.service->command_fd(), POLLIN, 0};
    ASSERT_EQ(::poll(&p, 1, 2000), 1);
    hid::Command got;
    ASSERT_TRUE(t.service->pop_command(got));
    EXPECT_EQ(got.request_id, 0x0102);
    EXPECT_TRUE(std::holds_alternative<hid::GetInfo>(got.args));
    EXPECT_FALSE(t.service->pop_command(got));
    EXPECT_EQ(::poll(&p, 1, 0), 0);
    EXPECT_EQ(t.service->stats().commands_received, 1U);
    EXPECT_EQ(count_id(t.host->sent(), hid::ReportId::kReply),
              0U);  // the control loop answers, not the service
}

TEST(HidServiceCommands, MalformedCommandIsAnsweredMalformedEchoingRawBytes) {
    ServiceOnFakeHost t;
    // start-scan, request 0x1234, columns = 0: out of range
    t.host->push_report(report64({0x10, 0x34, 0x12, 0x03, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x00, 0x00}));
    const auto reply = first_reply(*t.host);
    ASSERT_EQ(reply.size(), 64U);
    const std::vector<std::uint8_t> expected{0x03, 0x34, 0x12, 0x03, 0x04, 0x00, 0x01, 0x00, 0x00};
    EXPECT_TRUE(std::equal(expected.begin(), expected.end(), reply.begin()));
    hid::Command got;
    EXPECT_FALSE(t.service->pop_command(got));
    EXPECT_TRUE(eventually([&] { return t.service->stats().replies_sent == 1; }));  // counted after send()
    const HidServiceStats s = t.service->stats();
    EXPECT_EQ(s.commands_received, 1U);
    EXPECT_EQ(s.commands_malformed, 1U);
}

TEST(HidServiceCommands, UnknownOpcodeIsAnsweredUnknownOpcode) {
    ServiceOnFakeHost t;
    t.host->push_report(report64({0x10, 0x01, 0x80, 0x42}));
    const auto reply = first_reply(*t.host);
    ASSERT_EQ(reply.size(), 64U);
    const std::vector<std::uint8_t> expected{0x03, 0x01, 0x80, 0x42, 0x03, 0x00, 0x01, 0x00, 0x00};
    EXPECT_TRUE(std::equal(expected.begin(), expected.end(), reply.begin()));
    EXPECT_EQ(t.service->stats().commands_malformed, 1U);
}

TEST(HidServiceCommands, ReportOfTheWrongLengthIsAnsweredMalformed) {
    ServiceOnFakeHost t;
    std::vector<std::uint8_t> short_report(63, 0);
    short_report[0] = 0x10;
    short_report[1] = 0x22;
    short_report[3] = 0x06;
    t.host->push_report(short_report);
    const auto reply = first_reply(*t.host);
    ASSERT_EQ(reply.size(), 64U);
    const std::vector<std::uint8_t> expected{0x03, 0x22, 0x00, 0x06, 0x04};
    EXPECT_TRUE(std::equal(expected.begin(), expected.end(), reply.begin()));
    EXPECT_EQ(t.service->stats().commands_malformed, 1U);
}

TEST(HidServiceCommands, FullCommandQueueIsAnsweredBusyAndNothingIsDropped) {
    HidServiceOptions options;
    options.command_queue = 2;
    ServiceOnFakeHost t(options);
    for (std::uint16_t id = 1; id <= 3; ++id) t.host->push_report(command_report({id, hid::Stop{}}));
    const auto reply = first_reply(*t.host);
    ASSERT_EQ(reply.size(), 64U);
    const std::vector<std::uint8_t> expected{0x03, 0x03, 0x00, 0x06, 0x05, 0x00, 0x01, 0x00, 0x00};  // busy
    EXPECT_TRUE(std::equal(expected.begin(), expected.end(), reply.begin()));
    hid::Command got;
    ASSERT_TRUE(t.service->pop_command(got));
    EXPECT_EQ(got.request_id, 1);
    ASSERT_TRUE(t.service->pop_command(got));
    EXPECT_EQ(got.request_id, 2);
    EXPECT_FALSE(t.service->pop_command(got));
    const HidServiceStats s = t.service->stats();
    EXPECT_EQ(s.commands_received, 3U);
    EXPECT_EQ(s.commands_refused, 1U);
    EXPECT_EQ(s.commands_malformed, 0U);
}

TEST(HidServiceCommands, CommandsArriveWithoutAnEndpointDescriptor) {
    ServiceOnFakeHost t({}, hid::ReportSize::kFullSpeed, [](FakeHost& host) { host.set_expose_fd(false); });
    const auto posted = Clock::now();
    t.host->push_report(command_report({77, hid::GetStatus{}}));
    hid::Command got;
    ASSERT_TRUE(eventually([&] { return t.service->pop_command(got); }));
    EXPECT_EQ(got.request_id, 77);
    // Short receive timeouts: picked up within a few slices, not after a long wait.
    EXPECT_LT(Clock::now() - posted, std::chrono::milliseconds{200});
}

TEST(HidServiceCommands, StartRefusesAMissingEndpoint) { EXPECT_EQ(HidService::start(nullptr), nullptr); }

}  // namespace
}  // namespace emask::firmware::daemon::testing
