// emaskd boots against the simulated appliance, reports Status at its
// documented rate, identifies itself, and answers every command — wrong ones
// included — with exactly one Reply.
#include <gtest/gtest.h>

#include "hil_steps.hpp"

namespace emask::firmware::daemon::testing {
namespace {

namespace ph = protocol::hid;

TEST(EmaskdHil, BootsToIdleAndReportsStatusBetweenTenAndThirtyHz) {
    const auto t0 = std::chrono::steady_clock::now();
    auto app = Appliance::start({});
    ASSERT_TRUE(app) << app.status().message();
    const double boot_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    report_figure("boot_to_idle_s", boot_s, "s");
    EXPECT_LT(boot_s, 20.0);
    DeviceClient& c = *(*app)->client;
    ASSERT_TRUE(c.last_status());
    EXPECT_EQ(c.last_status()->fault_bits, 0U) << describe(*c.last_status());
    EXPECT_EQ(c.last_status()->session_id, 0U);

    c.clear_status_history();
    c.pump(2000ms);
    const auto& h = c.status_history();
    ASSERT_GE(h.size(), 2U);
    const double span_s = static_cast<double>(h.back().received_us - h.front().received_us) / 1e6;
    const double host_hz = static_cast<double>(h.size() - 1) / span_s;
    const double device_hz =
        static_cast<double>(h.size() - 1) * 1e6 /
        static_cast<double>(h.back().status.timestamp_us - h.front().status.timestamp_us);
    report_figure("status_rate_hz", host_hz, "Hz");
    EXPECT_GE(host_hz, 10.0);
    EXPECT_LE(host_hz, 30.0);
    EXPECT_GE(device_hz, 10.0);
    EXPECT_LE(device_hz, 30.0);
    for (std::size_t i = 1; i < h.size(); ++i) {
        EXPECT_GT(h[i].status.timestamp_us, h[i - 1].status.timestamp_us) << i;
        EXPECT_EQ(h[i].status.state, ph::DaemonState::kIdle) << describe(h[i].status);
    }
    // The camera does not run in Idle: nothing is processed, nothing dropped.
    EXPECT_EQ(h.back().status.undelivered_report_count, h.front().status.undelivered_report_count);
}

TEST(EmaskdHil, GetInfoDescribesTheSimulatedBoard) {
    auto app = Appliance::start({});
    ASSERT_TRUE(app) << app.status().message();
    DeviceClient& c = *(*app)->client;
    auto r = c.command(ph::GetInfo{}, within(2s));
    ASSERT_TRUE(r) << r.status().message();
    ASSERT_EQ(r->result, ph::ResultCode::kOk);
    EXPECT_EQ(r->opcode, ph::Opcode::kGetInfo);
    auto info = ph::decode_info_reply(r->payload_bytes());
    ASSERT_TRUE(info.ok()) << info.error().message();
    EXPECT_EQ(info->protocol_version, ph::kProtocolVersion);
    EXPECT_EQ(info->report_size, c.endpoint().report_size());
    EXPECT_EQ(info->report_size, ph::ReportSize::kHighSpeed);  // boards/sim: hidsock ...:1024
    EXPECT_EQ(info->board_name.view(), "sim");
    EXPECT_FALSE(info->firmware_version.empty());
    EXPECT_GE(info->max_spots, 64U);
    EXPECT_LE(info->max_spots, ph::max_spots_per_frame(ph::ReportSize::kHighSpeed));
    for (std::uint32_t bit : {ph::capability::kScan, ph::capability::kTrack, ph::capability::kStorage})
        EXPECT_NE(info->capabilities & bit, 0U) << "capability bit " << bit;
    EXPECT_EQ(info->capabilities & ~ph::capability::kAll, 0U);
    // get-status: an empty ok Reply and a Status right after it.
    c.clear_status_history();
    auto st = c.command(ph::GetStatus{}, within(2s));
    ASSERT_TRUE(st) << st.status().message();
    EXPECT_EQ(st->result, ph::ResultCode::kOk);
    EXPECT_EQ(st->payload_length, 0U);
    EXPECT_TRUE(c.wait_status([](const ph::Status&) { return true; }, 500ms));
}

// A raw command report of the link's size: `opcode` at byte 3.
std::vector<std::uint8_t> raw_command(std::size_t n, std::uint16_t request_id, std::uint8_t opcode) {
    std::vector<std::uint8_t> r(n, 0);
    r[0] = 0x10;
    r[1] = static_cast<std::uint8_t>(request_id & 0xFF);
    r[2] = static_cast<std::uint8_t>(request_id >> 8);
    r[3] = opcode;
    return r;
}

TEST(EmaskdHil, AnswersUnknownAndMalformedCommandsWithoutDroppingThem) {
    auto app = Appliance::start({});
    ASSERT_TRUE(app) << app.status().message();
    DeviceClient& c = *(*app)->client;
    const std::size_t n = c.endpoint().report_bytes();

    auto unknown = c.send_raw(raw_command(n, 0x4242, 0x7F), 0x4242, 2s);
    ASSERT_TRUE(unknown) << unknown.status().message();
    EXPECT_EQ(unknown->result, ph::ResultCode::kUnknownOpcode);
    EXPECT_EQ(static_cast<std::uint8_t>(unknown->opcode), 0x7F);  // echoed as received

    auto zero = c.send_raw(raw_command(n, 0x0101, 0x00), 0x0101, 2s);  // 0x00 is never an opcode
    ASSERT_TRUE(zero) << zero.status().message();
    EXPECT_TRUE(zero->result == ph::ResultCode::kUnknownOpcode || zero->result == ph::ResultCode::kMalformed)
        << ph::to_string(zero->result);

    auto padded = raw_command(n, 0x5151, 0x01);  // get-info with padding that is not zero
    padded[20] = 0xAA;
    auto malformed = c.send_raw(padded, 0x5151, 2s);
    ASSERT_TRUE(malformed) << malformed.status().message();
    EXPECT_EQ(malformed->result, ph::ResultCode::kMalformed);

    auto reserved =
        raw_command(n, 0x6161, 0x03);  // start-scan, 2048 columns, 10 deg/s, reserved option bit 15
    reserved[4] = 0x00;
    reserved[5] = 0x08;
    reserved[6] = 0x10;
    reserved[7] = 0x27;
    reserved[11] = 0x80;
    auto bad_bits = c.send_raw(reserved, 0x6161, 2s);
    ASSERT_TRUE(bad_bits) << bad_bits.status().message();
    EXPECT_EQ(bad_bits->result, ph::ResultCode::kMalformed);

    // Valid on the wire, not acceptable: exposure longer than the frame period.
    ph::StartTracking slow = tracking_request();
    slow.exposure_us = 20000;
    auto bad_arg = c.command(slow, within(2s));
    ASSERT_TRUE(bad_arg) << bad_arg.status().message();
    EXPECT_EQ(bad_arg->result, ph::ResultCode::kBadArgument);

    // Nothing of that changed the state or stopped the daemon.
    auto idle = wait_state(c, ph::DaemonState::kIdle, 1s);
    ASSERT_TRUE(idle) << idle.status().message();
    EXPECT_EQ(idle->fault_bits, 0U);
    auto info = c.command(ph::GetInfo{}, within(2s));
    ASSERT_TRUE(info) << info.status().message();
    EXPECT_EQ(info->result, ph::ResultCode::kOk);
    EXPECT_EQ(c.counters().stray_replies, 0U);
    EXPECT_TRUE((*app)->daemon->running());
}

TEST(EmaskdHil, RefusesCommandsThatDoNotFitTheState) {
    auto app = Appliance::start({});
    ASSERT_TRUE(app) << app.status().message();
    DeviceClient& c = *(*app)->client;
    // Idle: stop and clear-fault with nothing latched are harmless.
    auto stop_idle = c.command(ph::Stop{}, within(2s));
    ASSERT_TRUE(stop_idle) << stop_idle.status().message();
    EXPECT_EQ(stop_idle->result, ph::ResultCode::kOk);
    auto clear = c.command(ph::ClearFault{0}, within(2s));
    ASSERT_TRUE(clear) << clear.status().message();
    EXPECT_EQ(clear->result, ph::ResultCode::kOk);

    auto session = start_scan(c, 2048, 60000);
    ASSERT_TRUE(session) << session.status().message() << "\n" << (*app)->diagnostics();
    auto capturing = wait_capturing(c);
    ASSERT_TRUE(capturing) << capturing.status().message() << "\n" << (*app)->diagnostics();
    for (const ph::CommandArgs& args :
         {ph::CommandArgs{tracking_request()}, ph::CommandArgs{ph::StartScan{2048, 60000, 0}},
          ph::CommandArgs{ph::DeleteSession{*session}}}) {
        auto r = c.command(args, within(2s));
        ASSERT_TRUE(r) << r.status().message();
        EXPECT_EQ(r->result, ph::ResultCode::kBadState) << ph::to_string(ph::opcode_of(args));
    }
    ASSERT_EQ(c.last_status()->state, ph::DaemonState::kScanning) << describe(*c.last_status());
    // list-sessions stays allowed while scanning.
    auto listed = c.list_sessions();
    ASSERT_TRUE(listed) << listed.status().message();

    auto stop = c.command(ph::Stop{}, within(2s));
    ASSERT_TRUE(stop) << stop.status().message();
    EXPECT_EQ(stop->result, ph::ResultCode::kOk);
    auto idle = wait_state(c, ph::DaemonState::kIdle, 10s);
    ASSERT_TRUE(idle) << idle.status().message() << "\n" << (*app)->diagnostics();
    auto entry = wait_session(c, *session, 10s);
    ASSERT_TRUE(entry) << entry.status().message();
    EXPECT_FALSE(entry->complete);  // stopped by the host
    EXPECT_EQ(entry->kind, ph::SessionKind::kScan);
}

}  // namespace
}  // namespace emask::firmware::daemon::testing
