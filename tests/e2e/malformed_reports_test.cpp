// Malformed and wrongly sized command reports sent to the appliance
// (docs/testing-e2e.md). Well-sized but malformed Commands get a Reply that
// says so (docs/protocol.md §1.6, §1.8: unknown-opcode with the byte echoed,
// malformed with the request id echoed); reports of the wrong length never
// reach the device (docs/sim/hid.md §2, §3.3: the link does not deliver a
// report that is not its N, and hangs up on an end whose record does not
// decode). Through all of it the daemon stays Idle, answers `emask status`,
// and keeps its sessions.
#include <gtest/gtest.h>

#include <vector>

#include "emask/protocol/hid/hid.hpp"
#include "raw_hid_host.hpp"
#include "scenario.hpp"

namespace emask::e2e {
namespace {

using namespace std::chrono_literals;
namespace ph = protocol::hid;

// A Command report of N bytes: Report ID 0x10, request id, opcode, zeros.
std::vector<std::uint8_t> raw_command(std::size_t n, std::uint16_t request_id, std::uint8_t opcode) {
    std::vector<std::uint8_t> r(n, 0);
    r[0] = 0x10;
    r[1] = static_cast<std::uint8_t>(request_id);
    r[2] = static_cast<std::uint8_t>(request_id >> 8);
    r[3] = opcode;
    return r;
}

void expect_idle_and_answering(const Scenario& s, const char* after) {
    auto st = s.status_json();
    ASSERT_TRUE(st) << "after " << after << ": " << st.status().message() << "\n" << s.diagnostics();
    EXPECT_EQ(st->value("state", ""), "idle") << after << ": " << st->dump();
    EXPECT_EQ(st->value("fault_bits", 1U), 0U) << after << ": " << st->dump();
    EXPECT_TRUE(s.app->daemon->running()) << after;
}

TEST(E2eMalformed, MalformedCommandsAreAnsweredAsSuchAndTheDaemonStaysIdle) {
    auto s = Scenario::start();
    ASSERT_TRUE(s) << s.status().message();
    const Scenario& sc = **s;
    {
        auto c = sc.host_client();
        ASSERT_TRUE(c) << c.status().message();
        const std::size_t n = c->endpoint().report_bytes();
        ASSERT_TRUE(n == 64 || n == 1024) << n;

        auto unknown = c->send_raw(raw_command(n, 0x4242, 0x7F), 0x4242, 2s);
        ASSERT_TRUE(unknown) << unknown.status().message();
        EXPECT_EQ(unknown->result, ph::ResultCode::kUnknownOpcode) << ph::to_string(unknown->result);
        EXPECT_EQ(static_cast<std::uint8_t>(unknown->opcode), 0x7F);  // echoed as received

        auto zero = c->send_raw(raw_command(n, 0x0101, 0x00), 0x0101, 2s);  // 0x00 is never an opcode
        ASSERT_TRUE(zero) << zero.status().message();
        EXPECT_TRUE(zero->result == ph::ResultCode::kUnknownOpcode ||
                    zero->result == ph::ResultCode::kMalformed)
            << ph::to_string(zero->result);

        auto padded = raw_command(n, 0x5151, 0x01);  // get-info with padding that is not zero
        padded[n - 1] = 0xAA;
        auto bad_padding = c->send_raw(padded, 0x5151, 2s);
        ASSERT_TRUE(bad_padding) << bad_padding.status().message();
        EXPECT_EQ(bad_padding->result, ph::ResultCode::kMalformed) << ph::to_string(bad_padding->result);

        // start-scan, 2048 columns at 10 deg/s, reserved option bit 15 set:
        // refused before anything moves.
        auto reserved = raw_command(n, 0x6161, 0x03);
        reserved[4] = 0x00;
        reserved[5] = 0x08;
        reserved[6] = 0x10;
        reserved[7] = 0x27;
        reserved[11] = 0x80;
        auto bad_bits = c->send_raw(reserved, 0x6161, 2s);
        ASSERT_TRUE(bad_bits) << bad_bits.status().message();
        EXPECT_EQ(bad_bits->result, ph::ResultCode::kMalformed) << ph::to_string(bad_bits->result);

        // set-spots with more seeds in the report than the whole list.
        auto inconsistent = raw_command(n, 0x7171, 0x05);
        inconsistent[6] = 1;  // total 1
        inconsistent[8] = 3;  // count 3
        auto bad_count = c->send_raw(inconsistent, 0x7171, 2s);
        ASSERT_TRUE(bad_count) << bad_count.status().message();
        EXPECT_EQ(bad_count->result, ph::ResultCode::kMalformed) << ph::to_string(bad_count->result);

        // A report that is not a Command at all (Report ID 0x11): the host's
        // endpoint refuses to send an input report id, so it never leaves.
        auto not_command = raw_command(n, 0x0202, 0x01);
        not_command[0] = 0x11;
        auto bad_id = c->send_raw(not_command, 0x0202, 2s);
        EXPECT_FALSE(bad_id) << "an output report with Report ID 0x11 was sent";

        // None of them started anything: a good command still works at once.
        auto info = c->info();
        ASSERT_TRUE(info) << info.status().message();
        EXPECT_EQ(c->counters().stray_replies, 0U);
    }
    expect_idle_and_answering(sc, "malformed commands");
}

TEST(E2eMalformed, WronglySizedReportsNeverReachTheDeviceAndTheHostEndIsHungUpOnForUndecodableRecords) {
    auto s = Scenario::start();
    ASSERT_TRUE(s) << s.status().message();
    const Scenario& sc = **s;
    const std::string socket = sc.app->sim.endpoint("hid");

    // A whole, valid get-info, but 64 bytes on the link's N: a well-formed
    // record the bus does not deliver (the slot takes only N-byte reports).
    {
        auto raw = RawHidHost::connect(socket);
        ASSERT_TRUE(raw) << raw.status().message();
        const std::size_t n = raw->report_bytes();
        ASSERT_TRUE(n == 64 || n == 1024) << n;
        const std::size_t wrong = n == 1024 ? 64 : 1024;
        ASSERT_TRUE(raw->send_report(raw_command(wrong, 0x3131, 0x01)));
        const RawHidSeen seen = raw->read_for(1000ms);
        EXPECT_FALSE(seen.closed);
        EXPECT_EQ(seen.collected, 0) << "the bus took a " << wrong << "-byte report on a " << n
                                     << "-byte link";
        std::size_t replies = 0, statuses = 0;
        for (const auto& report : seen.reports) {
            EXPECT_EQ(report.size(), n);
            replies += !report.empty() && report[0] == 0x03 ? 1 : 0;
            statuses += !report.empty() && report[0] == 0x02 ? 1 : 0;
        }
        EXPECT_EQ(replies, 0U) << "the device answered a report it should never have seen";
        EXPECT_GE(statuses, 5U);  // Status keeps coming at 10-30 Hz: the device is fine, the link is up

        // The right size on the same connection is delivered and answered.
        ASSERT_TRUE(raw->send_report(raw_command(n, 0x3232, 0x01)));
        const RawHidSeen answered = raw->read_for(1000ms);
        EXPECT_GE(answered.collected, 1);
        bool reply = false;
        for (const auto& report : answered.reports)
            reply =
                reply || (report.size() == n && report[0] == 0x03 && report[1] == 0x32 && report[2] == 0x32);
        EXPECT_TRUE(reply) << "no Reply to the good get-info";
    }
    // Undersized and oversized report records do not decode: the link hangs
    // up on the host end that sent them (protocol_errors).
    for (const std::size_t bad : {std::size_t{100}, std::size_t{63}, std::size_t{2000}}) {
        auto raw = RawHidHost::connect(socket);
        ASSERT_TRUE(raw) << bad << ": " << raw.status().message();
        ASSERT_TRUE(raw->send_report(raw_command(bad, 0x3333, 0x01)));
        const RawHidSeen seen = raw->read_for(2000ms);
        EXPECT_TRUE(seen.closed) << "a " << bad << "-byte report record did not end the connection";
        for (const auto& report : seen.reports) EXPECT_NE(report[0], 0x03) << bad << ": a Reply came back";
    }
    expect_idle_and_answering(sc, "wrongly sized reports");
    const CliResult devices = sc.cli({"devices", "--json"}, 15s);
    ASSERT_EQ(devices.exit_code, 0) << devices.describe();
    auto list = nlohmann::json::parse(devices.out, nullptr, false);
    ASSERT_TRUE(list.is_array()) << devices.out;
    ASSERT_EQ(list.size(), 1U) << devices.out;
    EXPECT_EQ(list[0].value("url", ""), sc.device_url()) << devices.out;
}

}  // namespace
}  // namespace emask::e2e
