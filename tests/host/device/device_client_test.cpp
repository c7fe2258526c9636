// DeviceClient against a scripted in-process endpoint: retries and request
// ids, late and stray replies, the error text of every result code, frame
// reassembly and frame_seq gaps, Status handling, and blob transfers with a
// gap, a CRC mismatch and a caller's prefix.
#include <gtest/gtest.h>

#include <memory>

#include "device/device_client.hpp"
#include "device/frame_seq.hpp"
#include "emask/protocol/crc32.hpp"
#include "fake_endpoint.hpp"

namespace emask::host::device {
namespace {

using namespace std::chrono_literals;
using testing::FakeEndpoint;
using testing::reply_to;
namespace ph = protocol::hid;

struct Rig {
    explicit Rig(FakeEndpoint::Responder responder) {
        auto ep = std::make_unique<FakeEndpoint>(std::move(responder));
        fake = ep.get();
        client = std::make_unique<DeviceClient>(DeviceClient::adopt(std::move(ep)));
    }
    FakeEndpoint* fake = nullptr;
    std::unique_ptr<DeviceClient> client;
};

// Reads until nothing more is queued (independent of the machine's speed).
void drain(DeviceClient& client) {
    while (client.pump_one(0)) {
    }
}

std::chrono::milliseconds since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - t0);
}

// ---- commands ----

TEST(DeviceClient, RetriesAnIdempotentCommandWithTheSameRequestId) {
    int seen = 0;
    Rig rig([&](const ph::Command& cmd, FakeEndpoint& ep) {
        if (++seen == 3) ep.push(reply_to(cmd));  // the first two tries go unanswered
    });
    auto r = rig.client->command(ph::GetStatus{}, CommandPolicy{30ms, 2});
    ASSERT_TRUE(r) << r.status().message();
    ASSERT_EQ(rig.fake->sent.size(), 3U);
    EXPECT_EQ(rig.fake->sent[0].request_id, rig.fake->sent[2].request_id);
    EXPECT_EQ(rig.fake->sent[1].request_id, r->request_id);
    EXPECT_EQ(rig.client->counters().command_retries, 2U);
    EXPECT_EQ(rig.client->counters().commands_sent, 3U);
}

TEST(DeviceClient, GivesUpAfterTheLastTryNamingOpcodeTriesAndTimeout) {
    Rig rig([](const ph::Command&, FakeEndpoint&) {});
    const auto t0 = std::chrono::steady_clock::now();
    auto r = rig.client->command(ph::GetInfo{}, CommandPolicy{40ms, 2});
    const auto took = since(t0);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.status().code(), StatusCode::kTimeout);
    EXPECT_NE(r.status().message().find("get-info"), std::string::npos) << r.status().message();
    EXPECT_NE(r.status().message().find("3 tries of 40 ms"), std::string::npos) << r.status().message();
    EXPECT_EQ(rig.fake->sent.size(), 3U);
    EXPECT_GE(took, 120ms);
    EXPECT_LT(took, 1000ms);
}

TEST(DeviceClient, NeverRetriesStartCommands) {
    Rig rig([](const ph::Command&, FakeEndpoint&) {});
    auto r = rig.client->command(ph::StartScan{16, 36000, 0}, CommandPolicy{30ms, 3});
    ASSERT_FALSE(r);
    EXPECT_EQ(rig.fake->sent.size(), 1U);
    EXPECT_EQ(rig.client->counters().command_retries, 0U);
    EXPECT_NE(r.status().message().find("start-scan"), std::string::npos);
    EXPECT_NE(r.status().message().find("1 try"), std::string::npos) << r.status().message();
}

TEST(DeviceClient, MatchesRepliesByRequestIdAndKeepsStrays) {
    Rig rig([](const ph::Command& cmd, FakeEndpoint& ep) {
        ph::Reply other = reply_to(cmd);
        other.request_id = static_cast<std::uint16_t>(cmd.request_id + 100);
        ep.push(other);
        ep.push(reply_to(cmd, ph::ResultCode::kLimited));
    });
    auto r = rig.client->command(ph::Stop{}, CommandPolicy{200ms, 0});
    ASSERT_TRUE(r) << r.status().message();
    EXPECT_EQ(r->result, ph::ResultCode::kLimited);
    EXPECT_EQ(rig.client->counters().stray_replies, 1U);
    ASSERT_EQ(rig.client->stray_replies().size(), 1U);
    EXPECT_EQ(rig.client->stray_replies()[0].request_id, r->request_id + 100);
}

TEST(DeviceClient, ALateReplyToTheFirstTryCountsAndItsTwinIsNoStray) {
    Rig rig([](const ph::Command& cmd, FakeEndpoint& ep) { ep.push(reply_to(cmd), 70ms); });
    auto r = rig.client->command(ph::GetStatus{}, CommandPolicy{50ms, 2});
    ASSERT_TRUE(r) << r.status().message();
    EXPECT_EQ(rig.fake->sent.size(), 2U);  // the first try's reply came during the second
    EXPECT_EQ(rig.client->counters().command_retries, 1U);
    rig.client->pump(300ms);  // the second try's reply arrives too
    EXPECT_EQ(rig.client->counters().replies, 2U);
    EXPECT_EQ(rig.client->counters().stray_replies, 0U);
}

struct ResultCase {
    ph::ResultCode result;
    StatusCode code;
    const char* words;  // must appear in the message
};

TEST(DeviceClient, CheckReplyGivesEveryResultCodeItsOwnError) {
    ph::Status last;
    last.state = ph::DaemonState::kScanning;
    last.fault_bits = ph::fault::kEstop | ph::fault::kDriveHeartbeat;
    const ResultCase cases[] = {
        {ph::ResultCode::kOk, StatusCode::kOk, ""},
        {ph::ResultCode::kLimited, StatusCode::kOk, ""},
        {ph::ResultCode::kBadState, StatusCode::kUnsupported, "not allowed in state scanning"},
        {ph::ResultCode::kBadArgument, StatusCode::kInvalidArgument, "argument"},
        {ph::ResultCode::kUnknownOpcode, StatusCode::kUnsupported, "older firmware"},
        {ph::ResultCode::kMalformed, StatusCode::kProtocol, "could not decode"},
        {ph::ResultCode::kBusy, StatusCode::kBusy, "busy"},
        {ph::ResultCode::kNotFound, StatusCode::kNotFound, "no such session"},
        {ph::ResultCode::kStorageError, StatusCode::kIo, "storage"},
        {ph::ResultCode::kFaultActive, StatusCode::kUnsupported, "estop|drive_heartbeat"},
        {ph::ResultCode::kInternalError, StatusCode::kProtocol, "see its log"},
    };
    EXPECT_EQ(std::size(cases), ph::kMaxResultCode + 1U);
    for (const ResultCase& c : cases) {
        ph::Reply r;
        r.opcode = ph::Opcode::kStartScan;
        r.result = c.result;
        const Status s = check_reply(r, last);
        EXPECT_EQ(s.code(), c.code) << ph::to_string(c.result);
        if (c.code == StatusCode::kOk) continue;
        EXPECT_NE(s.message().find("start-scan"), std::string::npos) << s.message();
        EXPECT_NE(s.message().find(ph::to_string(c.result)), std::string::npos) << s.message();
        EXPECT_NE(s.message().find(c.words), std::string::npos) << s.message();
    }
    ph::Reply bad_state;
    bad_state.result = ph::ResultCode::kBadState;
    EXPECT_NE(check_reply(bad_state, std::nullopt).message().find("state unknown"), std::string::npos);
}

TEST(DeviceClient, CommandOkTurnsARefusalIntoAnError) {
    Rig rig([](const ph::Command& cmd, FakeEndpoint& ep) {
        ph::Status st;
        st.state = ph::DaemonState::kFault;
        st.fault_bits = ph::fault::kCameraStall;
        ep.push(st);
        ep.push(reply_to(cmd, ph::ResultCode::kFaultActive));
    });
    auto r = rig.client->command_ok(ph::StartTracking{}, CommandPolicy{200ms, 0});
    ASSERT_FALSE(r);
    EXPECT_EQ(r.status().code(), StatusCode::kUnsupported);
    EXPECT_NE(r.status().message().find("camera_stall"), std::string::npos) << r.status().message();
}

TEST(DeviceClient, FaultNamesJoinsBitNames) {
    EXPECT_EQ(fault_names(0), "none");
    EXPECT_EQ(fault_names(ph::fault::kEstop), "estop");
    EXPECT_EQ(fault_names(ph::fault::kEstop | ph::fault::kDriveHeartbeat), "estop|drive_heartbeat");
    EXPECT_EQ(fault_names(1U << 31), "bit31");
}

TEST(DeviceClient, InfoAndStatusDecode) {
    Rig rig([](const ph::Command& cmd, FakeEndpoint& ep) {
        if (std::holds_alternative<ph::GetInfo>(cmd.args)) {
            ph::InfoReply info;
            info.max_spots = 64;
            info.board_name = *ph::InfoText::from("fake");
            ep.push(*ph::make_reply(cmd.request_id, ph::Opcode::kGetInfo, ph::ResultCode::kOk, info));
        } else {
            ep.push(reply_to(cmd));
            ph::Status st;
            st.state = ph::DaemonState::kTracking;
            st.session_id = 9;
            ep.push(st, 5ms);  // the Status follows the Reply
        }
    });
    auto info = rig.client->info();
    ASSERT_TRUE(info) << info.status().message();
    EXPECT_EQ(info->board_name.view(), "fake");
    EXPECT_EQ(info->max_spots, 64U);
    auto st = rig.client->status(CommandPolicy{300ms, 0});
    ASSERT_TRUE(st) << st.status().message();
    EXPECT_EQ(st->state, ph::DaemonState::kTracking);
    EXPECT_EQ(st->session_id, 9U);
}

// ---- frames ----

ph::FrameHeader header(std::uint32_t seq) {
    ph::FrameHeader h;
    h.frame_seq = seq;
    h.timestamp_us = 1000 + seq;
    h.width_px = 640;
    h.height_px = 480;
    return h;
}

std::vector<ph::SpotRecord> spots(std::size_t n) {
    std::vector<ph::SpotRecord> out(n);
    for (std::size_t i = 0; i < n; ++i) out[i].id = static_cast<std::uint16_t>(i);
    return out;
}

// Queues the parts of frame `seq` with `n` spots, leaving out part `skip`.
void push_frame(FakeEndpoint& ep, std::uint32_t seq, std::size_t n, int skip = -1) {
    const auto s = spots(n);
    const std::size_t parts = ph::reports_per_frame(n, ph::ReportSize::kFullSpeed);
    for (std::size_t p = 0; p < parts; ++p)
        if (static_cast<int>(p) != skip)
            ep.push(*ph::make_frame_part(header(seq), s, p, ph::ReportSize::kFullSpeed));
}

TEST(DeviceClient, AFrameMissingAPartIsCountedAndNeverPresented) {
    Rig rig(nullptr);
    ASSERT_EQ(ph::reports_per_frame(5, ph::ReportSize::kFullSpeed), 3U);
    push_frame(*rig.fake, 10, 5, 1);  // part 1 lost
    push_frame(*rig.fake, 11, 5);
    push_frame(*rig.fake, 12, 5, 2);  // last part lost: seen when frame 13 starts
    push_frame(*rig.fake, 13, 5);
    std::vector<std::uint32_t> presented;
    std::vector<std::size_t> spot_counts;
    rig.client->on_frame([&](const FrameView& f) {
        presented.push_back(f.header.frame_seq);
        spot_counts.push_back(f.spots.size());
    });
    drain(*rig.client);
    EXPECT_EQ(presented, (std::vector<std::uint32_t>{11, 13}));
    EXPECT_EQ(spot_counts, (std::vector<std::size_t>{5, 5}));
    EXPECT_EQ(rig.client->counters().frames, 2U);
    EXPECT_EQ(rig.client->counters().frames_incomplete, 2U);
    EXPECT_EQ(rig.client->counters().parts_orphaned, 1U);  // frame 10's part 2 had no start
    EXPECT_TRUE(rig.client->take_frames().empty());        // with a handler, nothing is queued
}

TEST(DeviceClient, CountsFrameSeqGapsAcrossTheU32Wrap) {
    Rig rig(nullptr);
    for (std::uint32_t seq : {0xFFFFFFFDU, 0xFFFFFFFEU, 0x00000001U, 0x00000002U, 0x00000006U})
        push_frame(*rig.fake, seq, 2);
    drain(*rig.client);
    const auto frames = rig.client->take_frames();
    ASSERT_EQ(frames.size(), 5U);
    EXPECT_EQ(frames[2].header.frame_seq, 1U);
    EXPECT_EQ(rig.client->counters().frame_seq_gaps, 2U);
    EXPECT_EQ(rig.client->counters().frames_skipped, 5U);  // 0xFFFFFFFF, 0; then 3, 4, 5
}

TEST(FrameSeqTracker, ReportsSkippedFramesAndTakesABackwardJumpAsARestart) {
    FrameSeqTracker t;
    EXPECT_EQ(t.complete(100), 0U);
    EXPECT_EQ(t.complete(101), 0U);
    EXPECT_EQ(t.complete(104), 2U);
    EXPECT_EQ(t.complete(104), 0U);          // a repeat
    EXPECT_EQ(t.complete(3), 0U);            // counter restarted
    EXPECT_EQ(t.complete(0xFFFFFFFFU), 0U);  // far back from 3: also a restart
    EXPECT_EQ(t.complete(1), 1U);            // ... and over the wrap: 0 was skipped
}

TEST(DeviceClient, FramesSkippedBeforeIsInTheView) {
    Rig rig(nullptr);
    push_frame(*rig.fake, 5, 1);
    push_frame(*rig.fake, 9, 1);
    std::vector<std::uint32_t> skipped;
    rig.client->on_frame([&](const FrameView& f) { skipped.push_back(f.frames_skipped_before); });
    drain(*rig.client);
    EXPECT_EQ(skipped, (std::vector<std::uint32_t>{0, 3}));
}

// ---- Status ----

TEST(DeviceClient, StatusHandlerSeesEveryStatusAndHistoryCanBeOff) {
    Rig rig(nullptr);
    for (int i = 0; i < 4; ++i) {
        ph::Status st;
        st.state = ph::DaemonState::kIdle;
        st.timestamp_us = static_cast<std::uint64_t>(i);
        rig.fake->push(st);
    }
    std::vector<std::uint64_t> seen;
    rig.client->on_status([&](const ReceivedStatus& s) { seen.push_back(s.status.timestamp_us); });
    while (rig.client->pump_one(5)) {
    }
    EXPECT_EQ(seen, (std::vector<std::uint64_t>{0, 1, 2, 3}));
    EXPECT_EQ(rig.client->status_history().size(), 4U);
    ASSERT_TRUE(rig.client->last_status());
    EXPECT_EQ(rig.client->last_status()->timestamp_us, 3U);

    rig.client->keep_status_history(false);
    EXPECT_TRUE(rig.client->status_history().empty());
    ph::Status st;
    st.state = ph::DaemonState::kTracking;
    rig.fake->push(st);
    auto got = rig.client->wait_status(
        [](const ph::Status& s) { return s.state == ph::DaemonState::kTracking; }, 200ms);
    ASSERT_TRUE(got) << got.status().message();  // wait_status works without the history
    EXPECT_TRUE(rig.client->status_history().empty());
    EXPECT_EQ(seen.size(), 5U);
    EXPECT_FALSE(rig.client->pump_one(0));
}

TEST(DeviceClient, WaitStatusTimesOutNamingTheLastState) {
    Rig rig(nullptr);
    ph::Status st;
    st.state = ph::DaemonState::kFault;
    st.fault_bits = ph::fault::kEstop;
    rig.fake->push(st);
    auto got =
        rig.client->wait_status([](const ph::Status& s) { return s.state == ph::DaemonState::kIdle; }, 50ms);
    ASSERT_FALSE(got);
    EXPECT_EQ(got.status().code(), StatusCode::kTimeout);
    EXPECT_NE(got.status().message().find("fault"), std::string::npos) << got.status().message();
    EXPECT_NE(got.status().message().find("estop"), std::string::npos) << got.status().message();
}

// ---- blobs ----

// A device end that serves one blob, dropping chunk `drop_chunk` of the
// first transfer and optionally lying about the CRC.
struct BlobDevice {
    std::vector<std::uint8_t> blob;
    int drop_chunk = -1;
    std::uint32_t crc_xor = 0;
    std::vector<std::uint32_t> offsets;  // every fetch-blob's offset
    void serve(const ph::Command& cmd, FakeEndpoint& ep) {
        const auto* fetch = std::get_if<ph::FetchBlob>(&cmd.args);
        if (fetch == nullptr) return;
        if (fetch->name.view() != "data.bin") {
            ep.push(reply_to(cmd, ph::ResultCode::kNotFound));
            return;
        }
        offsets.push_back(fetch->offset);
        const auto n = static_cast<std::uint16_t>(offsets.size());
        const ph::FetchBlobReply info{n, static_cast<std::uint32_t>(blob.size()),
                                      protocol::crc32(blob) ^ crc_xor};
        ep.push(*ph::make_reply(cmd.request_id, ph::Opcode::kFetchBlob, ph::ResultCode::kOk, info));
        const std::size_t cap = ph::blob_data_capacity(ph::ReportSize::kFullSpeed);
        int k = 0;
        for (std::size_t off = fetch->offset; off < blob.size(); off += cap, ++k) {
            if (n == 1 && k == drop_chunk) continue;
            ph::BlobChunk c;
            c.blob_id = n;
            c.offset = static_cast<std::uint32_t>(off);
            c.length = static_cast<std::uint16_t>(std::min(cap, blob.size() - off));
            std::copy_n(blob.begin() + static_cast<std::ptrdiff_t>(off), c.length, c.data.begin());
            ep.push(c);
        }
    }
};

std::vector<std::uint8_t> pattern(std::size_t n) {
    std::vector<std::uint8_t> out(n);
    for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<std::uint8_t>(i * 31 + 7);
    return out;
}

TEST(DeviceClient, FetchBlobResumesAfterAGap) {
    BlobDevice dev{pattern(1000), 4, 0, {}};
    Rig rig([&](const ph::Command& c, FakeEndpoint& ep) { dev.serve(c, ep); });
    std::uint64_t last_done = 0;
    std::uint64_t last_total = 0;
    auto got = rig.client->fetch_blob(3, "data.bin", 3s, {}, [&](std::uint64_t done, std::uint64_t total) {
        EXPECT_GE(done, last_done);
        last_done = done;
        last_total = total;
    });
    ASSERT_TRUE(got) << got.status().message();
    EXPECT_EQ(*got, dev.blob);
    const std::uint32_t cap = static_cast<std::uint32_t>(ph::blob_data_capacity(ph::ReportSize::kFullSpeed));
    EXPECT_EQ(dev.offsets, (std::vector<std::uint32_t>{0, 4 * cap}));
    EXPECT_EQ(rig.client->counters().blob_resumes, 1U);
    EXPECT_EQ(last_done, 1000U);
    EXPECT_EQ(last_total, 1000U);
}

TEST(DeviceClient, FetchBlobRefusesACrcMismatch) {
    BlobDevice dev{pattern(300), -1, 0x1, {}};
    Rig rig([&](const ph::Command& c, FakeEndpoint& ep) { dev.serve(c, ep); });
    auto got = rig.client->fetch_blob(3, "data.bin", 2s);
    ASSERT_FALSE(got);
    EXPECT_EQ(got.status().code(), StatusCode::kProtocol);
    EXPECT_NE(got.status().message().find("CRC-32"), std::string::npos) << got.status().message();
    EXPECT_NE(got.status().message().find("3/data.bin"), std::string::npos) << got.status().message();
}

TEST(DeviceClient, FetchBlobWithAPrefixAsksFromItsEndAndChecksTheWholeCrc) {
    BlobDevice dev{pattern(800), -1, 0, {}};
    Rig rig([&](const ph::Command& c, FakeEndpoint& ep) { dev.serve(c, ep); });
    const std::vector<std::uint8_t> prefix(dev.blob.begin(), dev.blob.begin() + 333);
    std::vector<std::pair<std::uint64_t, std::size_t>> sunk;
    auto got = rig.client->fetch_blob(
        3, "data.bin", 2s, prefix, {},
        [&](std::uint64_t off, std::span<const std::uint8_t> b) { sunk.emplace_back(off, b.size()); });
    ASSERT_TRUE(got) << got.status().message();
    EXPECT_EQ(dev.offsets, (std::vector<std::uint32_t>{333}));
    EXPECT_EQ(*got, std::vector<std::uint8_t>(dev.blob.begin() + 333, dev.blob.end()));
    ASSERT_FALSE(sunk.empty());
    EXPECT_EQ(sunk.front().first, 333U);

    std::vector<std::uint8_t> wrong = prefix;
    wrong[10] ^= 0xFF;
    auto bad = rig.client->fetch_blob(3, "data.bin", 2s, wrong);
    ASSERT_FALSE(bad);
    EXPECT_EQ(bad.status().code(), StatusCode::kProtocol);

    // A prefix that is the whole blob: nothing more to send, still checked.
    auto whole = rig.client->fetch_blob(3, "data.bin", 2s, dev.blob);
    ASSERT_TRUE(whole) << whole.status().message();
    EXPECT_TRUE(whole->empty());
    const std::vector<std::uint8_t> longer(900, 1);
    auto too_long = rig.client->fetch_blob(3, "data.bin", 2s, longer);
    ASSERT_FALSE(too_long);
    EXPECT_NE(too_long.status().message().find("fewer than"), std::string::npos)
        << too_long.status().message();
}

TEST(DeviceClient, FetchBlobNotFoundAndBadNames) {
    BlobDevice dev{pattern(10), -1, 0, {}};
    Rig rig([&](const ph::Command& c, FakeEndpoint& ep) { dev.serve(c, ep); });
    auto missing = rig.client->fetch_blob(3, "other.bin", 1s);
    ASSERT_FALSE(missing);
    EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
    auto bad = rig.client->fetch_blob(3, "../etc/passwd", 1s);
    ASSERT_FALSE(bad);
    EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
    EXPECT_TRUE(rig.fake->sent.size() == 1U);  // the bad name never went out
}

TEST(DeviceClient, ConnectRefusesAMalformedUrl) {
    auto c = DeviceClient::connect("usb:whatever", 100ms);
    ASSERT_FALSE(c);
    EXPECT_EQ(c.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(c.status().message().find("usb:whatever"), std::string::npos) << c.status().message();
}

}  // namespace
}  // namespace emask::host::device
