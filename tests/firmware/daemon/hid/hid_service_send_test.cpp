// HidService, device to host: priority order, Status rate, multi-part frames,
// reply retries and the frame_written hook.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <mutex>
#include <thread>

#include "emask/protocol/hid/blob_chunk.hpp"
#include "emask/protocol/hid/frame_assembler.hpp"
#include "emask/protocol/hid/status.hpp"
#include "hid_service_test_support.hpp"

namespace emask::firmware::daemon::testing {
namespace {

using namespace std::chrono_literals;

hid::Reply ok_reply(std::uint16_t request_id, hid::Opcode opcode) {
    hid::Reply r;
    r.request_id = request_id;
    r.opcode = opcode;
    r.result = hid::ResultCode::kOk;
    return r;
}

HidServiceOptions slow_status() {
    HidServiceOptions o;
    o.status_period = 10s;  // only the Status sent at start, unless forced
    return o;
}

TEST(HidServiceSend, RepliesThenForcedStatusThenFramesThenBlobChunks) {
    ServiceOnFakeHost t(slow_status(), hid::ReportSize::kFullSpeed, [](FakeHost& h) { h.hold(); });
    // The HID thread is now stuck in its first send (the start-up Status).
    ASSERT_TRUE(eventually([&] { return t.host->sends_entered() >= 1; }));

    hid::BlobChunk chunk;
    chunk.blob_id = 5;
    chunk.length = 3;
    chunk.data = {1, 2, 3};
    ASSERT_TRUE(t.service->send_blob_chunk(chunk, 0ms));
    ASSERT_TRUE(t.service->post_frame(frame_header(1), spots(3), 0, 0));  // 2 parts
    ASSERT_TRUE(t.service->post_frame(frame_header(2), spots(1), 0, 0));  // 1 part
    ASSERT_TRUE(t.service->post_reply(ok_reply(9, hid::Opcode::kGetStatus)));
    hid::Status status;
    status.state = hid::DaemonState::kTracking;
    t.service->publish_status(status, true);
    t.host->release();

    ASSERT_TRUE(t.host->wait_for_sent([](const auto& sent) { return sent.size() >= 7; }));
    std::this_thread::sleep_for(20ms);  // nothing else may follow
    const auto sent = t.host->sent();
    std::vector<std::uint8_t> ids;
    for (const auto& r : sent) ids.push_back(id_of(r));
    const std::vector<std::uint8_t> expected{0x02, 0x03, 0x02, 0x01, 0x01, 0x01, 0x04};
    EXPECT_EQ(ids, expected);
    const auto forced = hid::decode_status(sent.at(2).bytes);
    ASSERT_TRUE(forced.ok());
    EXPECT_EQ(forced->state, hid::DaemonState::kTracking);
    const auto blob = hid::decode_blob_chunk(sent.at(6).bytes);
    ASSERT_TRUE(blob.ok());
    EXPECT_EQ(blob->blob_id, 5);
    EXPECT_EQ(blob->length, 3);
}

TEST(HidServiceSend, StatusStaysBetween10And25HzUnderAFrameFlood) {
    HidServiceOptions options;  // status_period 50 ms
    ServiceOnFakeHost t(options, hid::ReportSize::kFullSpeed,
                        [](FakeHost& h) { h.set_accept_delay(1000us); });  // a host polling every 1 ms
    std::atomic<bool> flooding{true};
    std::thread producer([&] {
        std::uint32_t seq = 0;
        const auto s = spots(3);
        while (flooding.load()) {
            (void)t.service->post_frame(frame_header(seq++), s, 0, 0);
            std::this_thread::sleep_for(200us);
        }
    });
    std::this_thread::sleep_for(650ms);
    flooding.store(false);
    producer.join();

    const auto sent = t.host->sent();
    const auto statuses = only(sent, hid::ReportId::kStatus);
    ASSERT_GE(statuses.size(), 2U);
    std::chrono::nanoseconds longest_gap{0};
    for (std::size_t i = 1; i < statuses.size(); ++i) {
        longest_gap = std::max<std::chrono::nanoseconds>(longest_gap, statuses[i].at - statuses[i - 1].at);
    }
    const double span_s = std::chrono::duration<double>(statuses.back().at - statuses.front().at).count();
    const double rate_hz = static_cast<double>(statuses.size() - 1) / span_s;
    EXPECT_LE(longest_gap, 100ms);  // >= 10 Hz at every moment
    EXPECT_GE(rate_hz, 10.0);
    EXPECT_LE(rate_hz, 25.0);
    // It really was a flood: the link was kept busy and the queue overflowed.
    EXPECT_GE(count_id(sent, hid::ReportId::kCentroidFrame), 200U);
    EXPECT_GT(t.service->stats().frames_refused, 0U);
}

TEST(HidServiceSend, MultiPartFrameGoesOutWholeOrNotAtAll) {
    HidServiceOptions options = slow_status();
    options.frame_queue_reports = 60;
    std::vector<FrameTimes> written;
    std::mutex written_mutex;
    options.frame_written = [&](const FrameTimes& times) {
        std::lock_guard<std::mutex> lock(written_mutex);
        written.push_back(times);
    };
    ServiceOnFakeHost t(options, hid::ReportSize::kFullSpeed, [](FakeHost& h) { h.hold(); });
    ASSERT_TRUE(eventually([&] { return t.host->sends_entered() >= 1; }));
    const auto frame = spots(100);                                      // 50 parts at N = 64
    EXPECT_TRUE(t.service->post_frame(frame_header(7), frame, 0, 0));   // 50 of 60 slots
    EXPECT_FALSE(t.service->post_frame(frame_header(8), frame, 0, 0));  // only 10 left: none queued
    t.host->release();

    ASSERT_TRUE(t.host->wait_for_sent(
        [](const auto& sent) { return count_id(sent, hid::ReportId::kCentroidFrame) >= 50; }));
    std::this_thread::sleep_for(20ms);
    const auto parts = only(t.host->sent(), hid::ReportId::kCentroidFrame);
    ASSERT_EQ(parts.size(), 50U);
    std::vector<hid::SpotRecord> storage(512);
    hid::FrameAssembler assembler(storage);
    for (std::size_t p = 0; p < parts.size(); ++p) {
        const auto part = hid::decode_centroid_frame(parts[p].bytes);
        ASSERT_TRUE(part.ok());
        EXPECT_EQ(part->frame.frame_seq, 7U);
        EXPECT_EQ(part->part_index, p);
        EXPECT_EQ(assembler.accept(*part), p + 1 == parts.size()
                                               ? hid::FrameAssembler::Outcome::kFrameComplete
                                               : hid::FrameAssembler::Outcome::kPartStored);
    }
    ASSERT_EQ(assembler.spots().size(), 100U);
    EXPECT_TRUE(std::equal(frame.begin(), frame.end(), assembler.spots().begin()));

    const HidServiceStats s = t.service->stats();
    EXPECT_EQ(s.frames_posted, 1U);
    EXPECT_EQ(s.frames_refused, 1U);
    EXPECT_EQ(s.frame_reports_sent, 50U);
    EXPECT_EQ(s.frames_written, 1U);
    std::lock_guard<std::mutex> lock(written_mutex);
    ASSERT_EQ(written.size(), 1U);  // once, after the last part
    EXPECT_EQ(written[0].frame_seq, 7U);
}

TEST(HidServiceSend, FrameWrittenTimesAreMonotone) {
    HidServiceOptions options = slow_status();
    std::vector<FrameTimes> written;
    std::mutex written_mutex;
    options.frame_written = [&](const FrameTimes& times) {
        std::lock_guard<std::mutex> lock(written_mutex);
        written.push_back(times);
    };
    ServiceOnFakeHost t(options, hid::ReportSize::kHighSpeed, [](FakeHost& h) { h.set_accept_delay(200us); });
    const auto s = spots(80);  // 2 parts at N = 1024
    for (std::uint32_t seq = 0; seq < 20; ++seq) {
        const drivers::MonotonicUs now = drivers::monotonic_now_us();
        ASSERT_TRUE(t.service->post_frame(frame_header(seq, now - 3000), s, now - 1000, now));
        std::this_thread::sleep_for(300us);
    }
    ASSERT_TRUE(eventually([&] {
        std::lock_guard<std::mutex> lock(written_mutex);
        return written.size() >= 20;
    }));
    const drivers::MonotonicUs after = drivers::monotonic_now_us();
    std::lock_guard<std::mutex> lock(written_mutex);
    ASSERT_EQ(written.size(), 20U);
    for (std::size_t i = 0; i < written.size(); ++i) {
        const FrameTimes& f = written[i];
        EXPECT_EQ(f.frame_seq, i);
        EXPECT_LT(f.mid_exposure_us, f.dequeued_us);
        EXPECT_LT(f.dequeued_us, f.tracked_us);
        EXPECT_LE(f.tracked_us, f.written_us);
        EXPECT_LE(f.written_us, after);
        EXPECT_LT(f.written_us - f.tracked_us, 1'000'000U);  // written within a second of tracking
        if (i > 0) {
            EXPECT_LE(written[i - 1].written_us, f.written_us);
        }
    }
}

TEST(HidServiceSend, ReplyIsTriedThreeTimesOverAbout100Ms) {
    ServiceOnFakeHost t(slow_status());
    ASSERT_TRUE(t.host->wait_for_sent([](const auto& sent) { return sent.size() >= 1; }));  // start-up Status
    t.host->fail_next_sends(2);
    const auto posted = Clock::now();
    ASSERT_TRUE(t.service->post_reply(ok_reply(1, hid::Opcode::kStop)));
    ASSERT_TRUE(t.host->wait_for_sent(
        [](const auto& sent) { return count_id(sent, hid::ReportId::kReply) >= 1; }, 1000ms));
    const auto delivered = only(t.host->sent(), hid::ReportId::kReply).front().at;
    EXPECT_GE(delivered - posted, 90ms);   // two gaps of ~50 ms
    EXPECT_LE(delivered - posted, 400ms);  // not much more
    // The fake records the report before send() returns; the count follows.
    EXPECT_TRUE(eventually([&] { return t.service->stats().replies_sent == 1; }));
    EXPECT_EQ(t.service->stats().replies_not_delivered, 0U);

    t.host->fail_next_sends(3);
    ASSERT_TRUE(t.service->post_reply(ok_reply(2, hid::Opcode::kStop)));
    ASSERT_TRUE(eventually([&] { return t.service->stats().replies_not_delivered == 1; }, 1000ms));
    EXPECT_EQ(t.service->stats().replies_sent, 1U);
    EXPECT_EQ(count_id(t.host->sent(), hid::ReportId::kReply), 1U);
    EXPECT_GE(t.service->stats().undelivered(), 1U);
}

TEST(HidServiceSend, StatusCarriesTheUndeliveredCountAndABuildTime) {
    HidServiceOptions options;
    options.status_period = 20ms;
    options.send_timeout_ms = 2;
    ServiceOnFakeHost t(options);
    ASSERT_TRUE(t.host->wait_for_sent([](const auto& sent) { return sent.size() >= 1; }));
    t.host->fail_next_sends(3);
    ASSERT_TRUE(eventually([&] { return t.service->stats().status_not_delivered >= 3; }));
    const drivers::MonotonicUs before = drivers::monotonic_now_us();
    const std::size_t already = t.host->sent_count();
    ASSERT_TRUE(t.host->wait_for_sent([&](const auto& sent) { return sent.size() > already; }));
    const auto status = hid::decode_status(t.host->sent().back().bytes);
    ASSERT_TRUE(status.ok());
    EXPECT_GE(status->undelivered_report_count, 3U);
    EXPECT_LE(status->undelivered_report_count, t.service->stats().undelivered());
    EXPECT_GE(status->timestamp_us, before);
    EXPECT_LE(status->timestamp_us, drivers::monotonic_now_us());
}

TEST(HidServiceSend, OverlongPayloadsAreRefusedAtPost) {
    ServiceOnFakeHost t(slow_status());
    hid::Reply reply = ok_reply(3, hid::Opcode::kGetInfo);
    reply.payload_length = 56;  // 55 fit a 64-byte report
    EXPECT_FALSE(t.service->post_reply(reply));
    hid::BlobChunk chunk;
    chunk.length = 56;
    EXPECT_FALSE(t.service->send_blob_chunk(chunk, 0ms));
    reply.payload_length = 55;
    EXPECT_TRUE(t.service->post_reply(reply));
    const HidServiceStats s = t.service->stats();
    EXPECT_EQ(s.replies_refused, 1U);
    EXPECT_EQ(s.replies_invalid, 1U);
    EXPECT_EQ(s.blob_chunks_refused, 1U);
}

}  // namespace
}  // namespace emask::firmware::daemon::testing
