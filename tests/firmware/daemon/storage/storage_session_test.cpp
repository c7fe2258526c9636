// The storage worker's session side: begin/append/commit in posting order,
// refusal counting, abandon, store failures as events, shutdown.
#include <gtest/gtest.h>

#include <atomic>
#include <string>
#include <thread>

#include "emask/drivers/png.hpp"
#include "worker_support.hpp"

namespace emask::firmware::daemon::test {
namespace {

std::string line(int i) { return std::to_string(i) + ",frame," + std::to_string(i * 7) + "\n"; }

TEST(StorageSession, BeginAppendCommitGivesAVerifiableSessionWithEveryLineInOrder) {
    WorkerFixture f;
    ASSERT_TRUE(f.worker->begin_session(SessionKind::kTrack, nlohmann::json{{"who", "test"}}));
    // Posted before kSessionBegun arrives, as the pipeline does.
    std::string expected;
    for (int i = 0; i < 200; ++i) {  // within the 256 default slots
        ASSERT_TRUE(f.worker->append_record("tracks.csv", line(i))) << i;
        expected += line(i);
    }
    const std::string meta = "{\"frames\":200}";
    ASSERT_TRUE(f.worker->write_file("metadata.json", std::vector<std::uint8_t>(meta.begin(), meta.end())));
    ASSERT_TRUE(f.worker->commit(nlohmann::json{{"frames", 200}}));
    ASSERT_TRUE(f.worker->wait_idle(5s));

    StorageEvent begun, committed;
    ASSERT_TRUE(next_event(*f.worker, begun));
    EXPECT_EQ(begun.kind, StorageEvent::Kind::kSessionBegun);
    ASSERT_NE(begun.session_id, 0U);
    ASSERT_TRUE(next_event(*f.worker, committed));
    EXPECT_EQ(committed.kind, StorageEvent::Kind::kSessionCommitted);
    EXPECT_EQ(committed.session_id, begun.session_id);
    EXPECT_NE(committed.message.find("2 files"), std::string::npos) << committed.message;
    EXPECT_FALSE(f.worker->open_session().has_value());

    auto info = f.store.info(begun.session_id);
    ASSERT_TRUE(info) << info.error().message();
    EXPECT_TRUE(info->complete);
    EXPECT_EQ(info->metadata.value("frames", 0), 200);
    auto verify = f.store.verify(begun.session_id);
    ASSERT_TRUE(verify);
    EXPECT_TRUE(verify->ok());
    EXPECT_EQ(read_all(session_dir(f.store.root_dir(), begun.session_id) + "/tracks.csv"), expected);
    const StorageStats s = f.worker->stats();
    EXPECT_EQ(s.records_appended, 200U);
    EXPECT_EQ(s.record_bytes, expected.size());
    EXPECT_EQ(s.records_refused, 0U);
    EXPECT_EQ(s.files_written, 1U);
    EXPECT_EQ(s.write_failures, 0U);
}

TEST(StorageSession, BurstsFromAnotherThreadKeepPostingOrderAndCountEveryRefusal) {
    StorageWorkerOptions options;
    options.record_slots = 4;  // small, so the burst overflows it
    options.record_slot_bytes = 64;
    WorkerFixture f(hid::ReportSize::kFullSpeed, options);
    const SessionId id = f.begin();
    ASSERT_NE(id, 0U);
    constexpr int kLines = 3000;
    std::uint64_t refusals = 0;
    std::thread producer([&] {
        for (int i = 0; i < kLines; ++i)
            while (!f.worker->append_record("tracks.csv", line(i))) {
                ++refusals;
                std::this_thread::yield();
            }
    });
    producer.join();
    // Posted right behind the burst: must not overtake the queued records.
    ASSERT_TRUE(f.worker->commit(nullptr));
    ASSERT_TRUE(f.worker->wait_idle(10s));
    std::string expected;
    for (int i = 0; i < kLines; ++i) expected += line(i);
    EXPECT_EQ(read_all(session_dir(f.store.root_dir(), id) + "/tracks.csv"), expected);
    const StorageStats s = f.worker->stats();
    EXPECT_EQ(s.records_appended, static_cast<std::uint64_t>(kLines));
    EXPECT_EQ(s.records_refused, refusals);
}

TEST(StorageSession, JobsAndRecordsInterleaveInPostingOrder) {
    WorkerFixture f;
    const SessionId id = f.begin(SessionKind::kScan);
    ASSERT_NE(id, 0U);
    ASSERT_TRUE(f.worker->append_record("angles.csv", "0,0\n"));
    ASSERT_TRUE(f.worker->set_metadata(nlohmann::json{{"step", 1}}));
    ASSERT_TRUE(f.worker->append_record("angles.csv", "1,10\n"));
    ASSERT_TRUE(f.worker->write_file("a.bin", {1, 2, 3}));
    ASSERT_TRUE(f.worker->append_record("angles.csv", "2,20\n"));
    ASSERT_TRUE(f.worker->commit(nullptr));  // null keeps the metadata set above
    // A new session right away: the next records belong to it, not to the first.
    ASSERT_TRUE(f.worker->begin_session(SessionKind::kTrack, nlohmann::json::object()));
    ASSERT_TRUE(f.worker->append_record("tracks.csv", "second\n"));
    ASSERT_TRUE(f.worker->commit(nlohmann::json{{"second", true}}));
    ASSERT_TRUE(f.worker->wait_idle(5s));

    auto first = f.store.info(id);
    ASSERT_TRUE(first);
    EXPECT_EQ(first->metadata.value("step", 0), 1);
    EXPECT_EQ(read_all(session_dir(f.store.root_dir(), id) + "/angles.csv"), "0,0\n1,10\n2,20\n");
    const auto events = drain_events(*f.worker);
    ASSERT_EQ(events.size(), 3U);  // committed, begun, committed
    EXPECT_EQ(events[0].kind, StorageEvent::Kind::kSessionCommitted);
    EXPECT_EQ(events[1].kind, StorageEvent::Kind::kSessionBegun);
    const SessionId second = events[1].session_id;
    EXPECT_GT(second, id);
    EXPECT_EQ(events[2].kind, StorageEvent::Kind::kSessionCommitted);
    EXPECT_EQ(read_all(session_dir(f.store.root_dir(), second) + "/tracks.csv"), "second\n");
    EXPECT_FALSE(std::filesystem::exists(session_dir(f.store.root_dir(), second) + "/angles.csv"));
}

TEST(StorageSession, RefusalsAreCountedFullQueueTooLongAndNoSession) {
    StorageWorkerOptions options;
    options.record_slots = 3;
    options.record_slot_bytes = 16;
    options.job_queue = 2;
    options.host_queue = 1;
    WorkerFixture f(hid::ReportSize::kFullSpeed, options);
    EXPECT_EQ(f.worker->record_slot_bytes(), 16U);

    // No session open yet.
    EXPECT_FALSE(f.worker->append_record("tracks.csv", "x\n"));
    EXPECT_FALSE(f.worker->write_file("a.bin", {1}));
    EXPECT_FALSE(f.worker->commit(nullptr));
    ASSERT_NE(f.begin(), 0U);
    // Too long, empty, not a whole line, name too long.
    EXPECT_FALSE(f.worker->append_record("tracks.csv", std::string(16, 'x') + "\n"));
    EXPECT_TRUE(f.worker->append_record("tracks.csv", std::string(15, 'x') + "\n"));  // exactly one slot
    EXPECT_FALSE(f.worker->append_record("tracks.csv", ""));
    EXPECT_FALSE(f.worker->append_record("tracks.csv", "torn"));
    EXPECT_FALSE(f.worker->append_record(std::string(33, 'n'), "x\n"));
    ASSERT_TRUE(f.worker->wait_idle(2s));

    // Hold the worker inside a list-sessions reply, then fill every queue.
    f.host.hold_replies();
    ASSERT_TRUE(f.worker->list_sessions(1, 0));
    ASSERT_TRUE(f.host.wait_held());
    for (int i = 0; i < 3; ++i) EXPECT_TRUE(f.worker->append_record("tracks.csv", "r\n")) << i;
    EXPECT_FALSE(f.worker->append_record("tracks.csv", "r\n"));
    EXPECT_TRUE(f.worker->set_metadata(nlohmann::json{{"a", 1}}));
    EXPECT_TRUE(f.worker->set_metadata(nlohmann::json{{"a", 2}}));
    EXPECT_FALSE(f.worker->set_metadata(nlohmann::json{{"a", 3}}));
    EXPECT_TRUE(f.worker->delete_session(2, 99));
    EXPECT_FALSE(f.worker->fetch_blob(3, hid::FetchBlob{}));
    f.host.release();
    ASSERT_TRUE(f.worker->wait_idle(2s));

    const StorageStats s = f.worker->stats();
    EXPECT_EQ(s.records_refused, 1U + 4U + 1U);  // no session; too long/empty/torn/name; full
    EXPECT_EQ(s.jobs_refused, 2U + 1U);          // no session (write, commit); full
    EXPECT_EQ(s.host_requests, 2U);
    EXPECT_EQ(s.host_requests_refused, 1U);
    EXPECT_EQ(s.records_appended, 4U);
}

TEST(StorageSession, AbandonKeepsEveryFileAndMarksTheSessionIncomplete) {
    WorkerFixture f;
    const SessionId id = f.begin();
    ASSERT_NE(id, 0U);
    ASSERT_TRUE(f.worker->append_record("tracks.csv", "1\n2\n"));
    ASSERT_TRUE(f.worker->write_file("metadata.json", {'{', '}'}));
    ASSERT_TRUE(f.worker->abandon("operator stop", nlohmann::json{{"frames", 2}}));
    StorageEvent e;
    ASSERT_TRUE(next_event(*f.worker, e));
    EXPECT_EQ(e.kind, StorageEvent::Kind::kSessionAbandoned);
    EXPECT_EQ(e.session_id, id);
    EXPECT_EQ(e.code, hid::ResultCode::kOk);
    EXPECT_EQ(e.message, "operator stop");
    auto info = f.store.info(id);
    ASSERT_TRUE(info);
    EXPECT_FALSE(info->complete);
    EXPECT_EQ(info->incomplete_reason, "operator stop");
    EXPECT_EQ(info->metadata.value("frames", 0), 2);
    ASSERT_EQ(info->files.size(), 2U);
    EXPECT_EQ(read_all(session_dir(f.store.root_dir(), id) + "/tracks.csv"), "1\n2\n");
    EXPECT_FALSE(f.worker->append_record("tracks.csv", "3\n"));  // the session is closed
}

TEST(StorageSession, BeginBelowMinFreeBytesFailsAndItsRecordsAreRefused) {
    StoreLimits limits = open_limits();
    limits.min_free_bytes = 1ULL << 62;  // no disk has that much free
    WorkerFixture f(hid::ReportSize::kFullSpeed, {}, limits);
    ASSERT_TRUE(f.worker->begin_session(SessionKind::kScan, nlohmann::json::object()));
    // Accepted before the failure is known, dropped (and counted) by the worker.
    EXPECT_TRUE(f.worker->append_record("tracks.csv", "a\n"));
    EXPECT_TRUE(f.worker->append_record("tracks.csv", "b\n"));
    StorageEvent e;
    ASSERT_TRUE(next_event(*f.worker, e));
    EXPECT_EQ(e.kind, StorageEvent::Kind::kSessionBeginFailed);
    EXPECT_EQ(e.code, hid::ResultCode::kStorageError);
    EXPECT_NE(e.message.find("no-space"), std::string::npos) << e.message;
    ASSERT_TRUE(f.worker->wait_idle(2s));
    EXPECT_FALSE(f.worker->append_record("tracks.csv", "c\n"));
    EXPECT_FALSE(f.worker->commit(nullptr));
    const StorageStats s = f.worker->stats();
    EXPECT_EQ(s.records_refused, 3U);
    EXPECT_EQ(s.records_appended, 0U);
    EXPECT_EQ(s.jobs_refused, 1U);
    EXPECT_NE(s.last_error.find("no-space"), std::string::npos) << s.last_error;
    EXPECT_FALSE(f.worker->open_session().has_value());
}

TEST(StorageSession, NestedBeginFailsBusyAndLeavesTheOpenSessionAlone) {
    WorkerFixture f;
    const SessionId id = f.begin();
    ASSERT_NE(id, 0U);
    ASSERT_TRUE(f.worker->begin_session(SessionKind::kScan, nlohmann::json::object()));
    StorageEvent e;
    ASSERT_TRUE(next_event(*f.worker, e));
    EXPECT_EQ(e.kind, StorageEvent::Kind::kSessionBeginFailed);
    EXPECT_EQ(e.code, hid::ResultCode::kBusy);
    EXPECT_EQ(f.worker->open_session(), std::optional<SessionId>(id));
    EXPECT_TRUE(f.worker->append_record("tracks.csv", "still open\n"));
    ASSERT_TRUE(f.worker->commit(nullptr));
    ASSERT_TRUE(next_event(*f.worker, e));
    EXPECT_EQ(e.kind, StorageEvent::Kind::kSessionCommitted);
    EXPECT_EQ(read_all(session_dir(f.store.root_dir(), id) + "/tracks.csv"), "still open\n");
}

TEST(StorageSession, WriteFailuresAreCountedAndPostedOncePerSession) {
    WorkerFixture f;
    const SessionId id = f.begin(SessionKind::kScan);
    ASSERT_NE(id, 0U);
    ASSERT_TRUE(f.worker->append_record("tracks.csv", "kept\n"));
    ASSERT_TRUE(f.worker->write_file("manifest.json", {1}));  // reserved name
    ASSERT_TRUE(f.worker->write_file("x.tmp", {1}));          // reserved suffix
    ASSERT_TRUE(f.worker->append_record("tracks.csv", "kept too\n"));
    ASSERT_TRUE(f.worker->write_file("tracks.csv", {1}));  // an appendable file
    ASSERT_TRUE(
        f.worker->write_png("bad.png", PngBuffer{{1, 2}, 4, 4, 4, drivers::PngPixel::kGray8}));  // short
    ASSERT_TRUE(f.worker->commit(nullptr));
    ASSERT_TRUE(f.worker->wait_idle(2s));
    const auto events = drain_events(*f.worker);
    ASSERT_EQ(events.size(), 2U);
    EXPECT_EQ(events[0].kind, StorageEvent::Kind::kWriteFailed);
    EXPECT_EQ(events[0].session_id, id);
    EXPECT_EQ(events[0].code, hid::ResultCode::kNotFound);  // to_result_code(kBadName)
    EXPECT_NE(events[0].message.find("manifest.json"), std::string::npos) << events[0].message;
    EXPECT_EQ(events[1].kind, StorageEvent::Kind::kSessionCommitted);
    const StorageStats s = f.worker->stats();
    EXPECT_EQ(s.write_failures, 4U);
    EXPECT_NE(s.last_error.find("bad.png"), std::string::npos) << s.last_error;
    EXPECT_EQ(s.records_appended, 2U);
    EXPECT_EQ(read_all(session_dir(f.store.root_dir(), id) + "/tracks.csv"), "kept\nkept too\n");
}

TEST(StorageSession, PngIsEncodedOnTheWorkerAndStoredByteForByte) {
    WorkerFixture f;
    const SessionId id = f.begin(SessionKind::kScan);
    ASSERT_NE(id, 0U);
    PngBuffer image{{10, 20, 30, 0, 40, 50, 60, 0}, 3, 2, 4, drivers::PngPixel::kGray8};
    auto expected =
        drivers::encode_png(drivers::PngImage{image.pixels.data(), 3, 2, 4, drivers::PngPixel::kGray8});
    ASSERT_TRUE(expected);
    ASSERT_TRUE(f.worker->write_png("panorama.png", std::move(image)));
    ASSERT_TRUE(f.worker->commit(nullptr));
    ASSERT_TRUE(f.worker->wait_idle(2s));
    const std::string stored = read_all(session_dir(f.store.root_dir(), id) + "/panorama.png");
    EXPECT_EQ(stored, std::string(expected->begin(), expected->end()));
    EXPECT_EQ(f.worker->stats().files_written, 1U);
}

TEST(StorageSession, StoppingTheWorkerDrainsRecordsAndAbandonsTheOpenSession) {
    WorkerFixture f;
    const SessionId id = f.begin();
    ASSERT_NE(id, 0U);
    for (int i = 0; i < 50; ++i) ASSERT_TRUE(f.worker->append_record("tracks.csv", line(i)));
    f.worker.reset();
    std::string expected;
    for (int i = 0; i < 50; ++i) expected += line(i);
    auto info = f.store.info(id);
    ASSERT_TRUE(info) << info.error().message();
    EXPECT_FALSE(info->complete);
    EXPECT_EQ(info->incomplete_reason, "daemon stopping");
    EXPECT_EQ(read_all(session_dir(f.store.root_dir(), id) + "/tracks.csv"), expected);
}

}  // namespace
}  // namespace emask::firmware::daemon::test
