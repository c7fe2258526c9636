// DeviceClient against emask-sim's real virtual HID link, with a scripted
// device end in the test instead of emaskd: connecting before the device is
// there, replies among other reports, multi-part list-sessions, assembled
// frames, Status history, and a blob transfer that loses a chunk and must
// resume.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "device_client.hpp"
#include "emask/drivers/hid_endpoint.hpp"
#include "emask/protocol/crc32.hpp"
#include "emask/protocol/hid/hid.hpp"
#include "sim_process.hpp"

namespace emask::firmware::daemon::testing {
namespace {

namespace ph = protocol::hid;
using namespace std::chrono_literals;

// A device end at N = 64 that answers get-info, list-sessions (5 sessions:
// 3 parts) and fetch-blob (dropping chunk 3 of the first transfer), sends a
// 5-spot frame after get-info, and Status every 20 ms.
class ScriptedDevice {
public:
    explicit ScriptedDevice(std::string hid) : hid_(std::move(hid)) {
        for (std::size_t i = 0; i < blob_.size(); ++i) blob_[i] = static_cast<std::uint8_t>(i * 7 + 3);
        thread_ = std::thread([this] { run(); });
    }
    ~ScriptedDevice() {
        stop_ = true;
        thread_.join();
    }
    const std::vector<std::uint8_t>& blob() const { return blob_; }
    std::atomic<int> fetches{0};

private:
    void send(const std::vector<std::uint8_t>& report) {
        for (int i = 0; i < 200 && !stop_; ++i)
            if (dev_->send(report, 20)) return;
    }
    template <typename T>
    void send_encoded(const T& value) {
        std::vector<std::uint8_t> report(64);
        ASSERT_TRUE(ph::encode(value, report).ok());
        send(report);
    }
    void answer(const ph::Command& cmd) {
        if (std::holds_alternative<ph::GetInfo>(cmd.args)) {
            ph::InfoReply info;
            info.report_size = ph::ReportSize::kFullSpeed;
            info.max_spots = 64;
            info.board_name = *ph::InfoText::from("scripted");
            send_encoded(*ph::make_reply(cmd.request_id, ph::Opcode::kGetInfo, ph::ResultCode::kOk, info));
            ph::FrameHeader h;
            h.frame_seq = 77;
            h.timestamp_us = 123;
            std::vector<ph::SpotRecord> spots(5);
            for (std::size_t i = 0; i < spots.size(); ++i) spots[i].id = static_cast<std::uint16_t>(i + 10);
            for (std::size_t p = 0; p < ph::reports_per_frame(5, ph::ReportSize::kFullSpeed); ++p)
                send_encoded(*ph::make_frame_part(h, spots, p, ph::ReportSize::kFullSpeed));
        } else if (const auto* list = std::get_if<ph::ListSessions>(&cmd.args)) {
            const std::uint16_t total = 5;
            const std::uint8_t parts = 3;
            for (std::uint8_t p = 0; p < parts; ++p) {
                ph::SessionList l;
                l.start_index = static_cast<std::uint16_t>(list->start_index + p * 2);
                l.total_sessions = total;
                l.count = static_cast<std::uint8_t>(std::min<int>(2, total - l.start_index));
                for (std::uint8_t i = 0; i < l.count; ++i) {
                    l.entries[i].session_id = 100U - l.start_index - i;
                    l.entries[i].complete = i % 2 == 0;
                }
                send_encoded(*ph::make_reply(cmd.request_id, ph::ResultCode::kOk, l, p, parts));
            }
        } else if (const auto* fetch = std::get_if<ph::FetchBlob>(&cmd.args)) {
            if (fetch->name.view() != "blob.bin") {
                ph::Reply r;
                r.request_id = cmd.request_id;
                r.opcode = ph::Opcode::kFetchBlob;
                r.result = ph::ResultCode::kNotFound;
                send_encoded(r);
                return;
            }
            const int n = ++fetches;
            ph::FetchBlobReply info{static_cast<std::uint16_t>(n), static_cast<std::uint32_t>(blob_.size()),
                                    protocol::crc32(blob_)};
            send_encoded(*ph::make_reply(cmd.request_id, ph::Opcode::kFetchBlob, ph::ResultCode::kOk, info));
            const std::size_t cap = ph::blob_data_capacity(ph::ReportSize::kFullSpeed);
            for (std::size_t off = fetch->offset, k = 0; off < blob_.size(); off += cap, ++k) {
                if (n == 1 && k == 3) continue;  // lost on the first transfer
                ph::BlobChunk c;
                c.blob_id = info.blob_id;
                c.offset = static_cast<std::uint32_t>(off);
                c.length = static_cast<std::uint16_t>(std::min(cap, blob_.size() - off));
                std::copy_n(blob_.begin() + static_cast<std::ptrdiff_t>(off), c.length, c.data.begin());
                send_encoded(c);
            }
        }
    }
    void run() {
        std::this_thread::sleep_for(300ms);  // the client connects before the device is there
        auto dev = drivers::open_hid_device_endpoint("hidsock:" + hid_ + ":64", "scripted");
        ASSERT_TRUE(dev) << dev.status().message();
        dev_ = std::move(*dev);
        std::vector<std::uint8_t> rx(64);
        auto next_status = std::chrono::steady_clock::now();
        ph::Status st;
        st.state = ph::DaemonState::kIdle;
        while (!stop_) {
            if (std::chrono::steady_clock::now() >= next_status) {
                next_status += 20ms;
                st.timestamp_us = drivers::monotonic_now_us();
                std::vector<std::uint8_t> report(64);
                ASSERT_TRUE(ph::encode(st, report).ok());
                (void)dev_->send(report, 5);  // no host yet: dropped, as the daemon does
            }
            auto got = dev_->receive(rx, 5);
            if (!got) continue;
            auto cmd = ph::decode_command(std::span<const std::uint8_t>(rx.data(), *got));
            if (cmd) answer(*cmd);
        }
    }

    std::string hid_;
    std::unique_ptr<drivers::HidEndpoint> dev_;
    std::vector<std::uint8_t> blob_ = std::vector<std::uint8_t>(3000);
    std::atomic<bool> stop_{false};
    std::thread thread_;
};

TEST(DeviceClientHil, TalksToAScriptedDeviceThroughTheVirtualLink) {
    auto sim = sim::testing::SimProcess::start(std::vector<std::string>{});
    ASSERT_TRUE(sim) << sim.status().message();
    ScriptedDevice device(sim->endpoint("hid"));
    auto client = DeviceClient::connect("hidsock:" + sim->endpoint("hid"), 5000ms);
    ASSERT_TRUE(client) << client.status().message();
    EXPECT_EQ(client->endpoint().report_size(), ph::ReportSize::kFullSpeed);

    auto info = client->command(ph::GetInfo{}, within(2000ms));
    ASSERT_TRUE(info) << info.status().message();
    EXPECT_EQ(info->result, ph::ResultCode::kOk);
    auto decoded = ph::decode_info_reply(info->payload_bytes());
    ASSERT_TRUE(decoded.ok());
    EXPECT_EQ(decoded->board_name.view(), "scripted");

    // Status keeps coming at 50 Hz; the frame sent after get-info is assembled from 3 parts.
    auto idle =
        client->wait_status([](const ph::Status& s) { return s.state == ph::DaemonState::kIdle; }, 2000ms);
    ASSERT_TRUE(idle) << idle.status().message();
    client->pump(200ms);
    const auto frames = client->take_frames();
    ASSERT_EQ(frames.size(), 1U);
    EXPECT_EQ(frames[0].header.frame_seq, 77U);
    ASSERT_EQ(frames[0].spots.size(), 5U);
    EXPECT_EQ(frames[0].spots[4].id, 14U);
    EXPECT_TRUE(client->take_frames().empty());
    EXPECT_GE(client->status_history().size(), 5U);
    EXPECT_LE(client->status_history().size(), 200U);

    auto sessions = client->list_sessions(within(3000ms));
    ASSERT_TRUE(sessions) << sessions.status().message();
    ASSERT_EQ(sessions->size(), 5U);
    EXPECT_EQ((*sessions)[0].session_id, 100U);
    EXPECT_EQ((*sessions)[4].session_id, 96U);

    auto blob = client->fetch_blob(1, "blob.bin", 5000ms);
    ASSERT_TRUE(blob) << blob.status().message();
    EXPECT_EQ(*blob, device.blob());
    EXPECT_EQ(device.fetches.load(), 2);  // the gap made it ask again from the resume offset
    EXPECT_EQ(client->counters().blob_resumes, 1U);

    auto missing = client->fetch_blob(1, "none.bin", 2000ms);
    ASSERT_FALSE(missing);
    EXPECT_EQ(missing.status().code(), drivers::StatusCode::kNotFound);
    EXPECT_EQ(client->counters().undecodable, 0U);
    EXPECT_EQ(client->counters().stray_replies, 0U);
}

TEST(DeviceClientHil, ConnectGivesUpWhenNoDeviceComes) {
    auto sim = sim::testing::SimProcess::start(std::vector<std::string>{});
    ASSERT_TRUE(sim) << sim.status().message();
    const auto t0 = std::chrono::steady_clock::now();
    auto client = DeviceClient::connect("hidsock:" + sim->endpoint("hid"), 300ms);
    const auto took = std::chrono::steady_clock::now() - t0;
    ASSERT_FALSE(client);
    EXPECT_EQ(client.status().code(), drivers::StatusCode::kNotFound);
    EXPECT_GE(took, 300ms);
    EXPECT_LT(took, 3000ms);
}

}  // namespace
}  // namespace emask::firmware::daemon::testing
