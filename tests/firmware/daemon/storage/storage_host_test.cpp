// The storage worker's host side: list-sessions paging, fetch-blob with CRC
// and resume, not-found / busy answers, slow hosts, fetches interleaved with
// a recording. Replies are decoded from report bytes by FakeHost.
#include <gtest/gtest.h>

#include <string>

#include "daemon/storage/host_replies.hpp"
#include "emask/protocol/crc32.hpp"
#include "emask/protocol/hid/blob_receiver.hpp"
#include "emask/protocol/hid/capacity.hpp"
#include "emask/protocol/hid/reply_payloads.hpp"
#include "worker_support.hpp"

namespace emask::firmware::daemon::test {
namespace {

using firmware::test::commit_session;
using firmware::test::pseudo_random;

hid::SessionList list_of(const hid::Reply& reply) {
    auto list = hid::decode_session_list(reply.payload_bytes());
    EXPECT_TRUE(list) << list.error().message();
    return list ? *list : hid::SessionList{};
}

hid::FetchBlob fetch(SessionId id, std::string_view name, std::uint32_t offset) {
    hid::FetchBlob f;
    f.session_id = id;
    f.offset = offset;
    f.name = *hid::BlobName::from(name);
    return f;
}

// Sessions with one file "data.bin" each, committed straight into the store.
std::vector<SessionId> make_sessions(SessionStore& store, int n) {
    std::vector<SessionId> ids;
    for (int i = 0; i < n; ++i)
        ids.push_back(commit_session(store, 10 + i, static_cast<std::uint32_t>(i + 1)));
    return ids;
}

void expect_paging(hid::ReportSize size, int sessions) {
    SCOPED_TRACE("N=" + std::to_string(hid::report_bytes(size)) + " sessions=" + std::to_string(sessions));
    WorkerFixture f(size);
    const std::vector<SessionId> ids = make_sessions(f.store, sessions);
    const std::size_t per_part = hid::session_entries_per_reply(size);
    const std::size_t parts = (ids.size() + per_part - 1) / per_part;
    ASSERT_TRUE(f.worker->list_sessions(77, 0));
    ASSERT_TRUE(f.host.wait_replies(parts));
    ASSERT_TRUE(f.worker->wait_idle(2s));
    const auto replies = f.host.replies();
    ASSERT_EQ(replies.size(), parts);
    std::size_t next = 0;
    for (std::size_t p = 0; p < parts; ++p) {
        EXPECT_EQ(replies[p].request_id, 77);
        EXPECT_EQ(replies[p].opcode, hid::Opcode::kListSessions);
        EXPECT_EQ(replies[p].result, hid::ResultCode::kOk);
        EXPECT_EQ(replies[p].part_index, p);
        EXPECT_EQ(replies[p].part_count, parts);
        const hid::SessionList list = list_of(replies[p]);
        EXPECT_EQ(list.start_index, next);
        EXPECT_EQ(list.total_sessions, ids.size());
        EXPECT_EQ(list.count, std::min(per_part, ids.size() - next));
        for (const hid::SessionEntry& e : list.used_entries()) {
            EXPECT_EQ(e.session_id, ids[ids.size() - 1 - next]) << "newest first, entry " << next;
            EXPECT_TRUE(e.complete);
            EXPECT_EQ(e.file_count, 1);
            ++next;
        }
    }
    EXPECT_EQ(next, ids.size());
}

TEST(StorageHost, ListSessionsPagesAtFullSpeed) { expect_paging(hid::ReportSize::kFullSpeed, 64); }

TEST(StorageHost, ListSessionsPagesAtHighSpeed) { expect_paging(hid::ReportSize::kHighSpeed, 120); }

TEST(StorageHost, ListSessionsFromAStartIndexAndOfAnEmptyStore) {
    WorkerFixture f(hid::ReportSize::kFullSpeed);
    ASSERT_TRUE(f.worker->list_sessions(1, 0));
    ASSERT_TRUE(f.host.wait_replies(1));
    ASSERT_TRUE(f.worker->wait_idle(2s));
    auto replies = f.host.replies();
    ASSERT_EQ(replies.size(), 1U);
    EXPECT_EQ(replies[0].part_count, 1);
    EXPECT_EQ(list_of(replies[0]).count, 0);
    EXPECT_EQ(list_of(replies[0]).total_sessions, 0);

    const auto ids = make_sessions(f.store, 5);
    f.host.clear();
    ASSERT_TRUE(f.worker->list_sessions(2, 3));
    ASSERT_TRUE(f.host.wait_replies(1));
    ASSERT_TRUE(f.worker->wait_idle(2s));
    replies = f.host.replies();
    ASSERT_EQ(replies.size(), 1U);
    const hid::SessionList list = list_of(replies[0]);
    EXPECT_EQ(list.start_index, 3);
    EXPECT_EQ(list.total_sessions, 5);
    ASSERT_EQ(list.count, 2);
    EXPECT_EQ(list.entries[0].session_id, ids[1]);
    EXPECT_EQ(list.entries[1].session_id, ids[0]);
}

TEST(StorageHostReplies, ListPartsAreCappedAt255AndStartBeyondTheEndIsEmpty) {
    std::vector<hid::SessionEntry> entries(1024);
    for (std::size_t i = 0; i < entries.size(); ++i)
        entries[i].session_id = static_cast<std::uint32_t>(2000 - i);
    const auto full = session_list_replies(9, entries, 0, hid::ReportSize::kFullSpeed);
    ASSERT_EQ(full.size(), 255U);  // 2 entries each: 510 of 1024, the host asks again from 510
    const hid::SessionList last = list_of(full.back());
    EXPECT_EQ(last.start_index, 508);
    EXPECT_EQ(last.count, 2);
    EXPECT_EQ(full.back().part_index, 254);
    const auto high = session_list_replies(9, entries, 0, hid::ReportSize::kHighSpeed);
    ASSERT_EQ(high.size(), 21U);  // 20 x 50 + 24
    EXPECT_EQ(list_of(high.back()).count, 24);
    EXPECT_EQ(list_of(high.back()).start_index, 1000);
    const auto beyond = session_list_replies(9, entries, 5000, hid::ReportSize::kHighSpeed);
    ASSERT_EQ(beyond.size(), 1U);
    EXPECT_EQ(list_of(beyond[0]).count, 0);
    EXPECT_EQ(list_of(beyond[0]).start_index, 1024);
    const hid::Reply r = status_reply(4, hid::Opcode::kDeleteSession, hid::ResultCode::kBusy);
    EXPECT_EQ(r.payload_length, 0);
    EXPECT_EQ(r.part_count, 1);
    EXPECT_EQ(r.opcode, hid::Opcode::kDeleteSession);
}

TEST(StorageHost, FetchBlobRoundTripsWithCrcAndResumesFromAnOffset) {
    WorkerFixture f(hid::ReportSize::kFullSpeed);
    auto w = f.store.begin_session(SessionKind::kScan, nlohmann::json::object());
    ASSERT_TRUE(w);
    const std::string data = pseudo_random(5000, 7);
    ASSERT_TRUE(w->write_file("panorama.png", bytes_of(data)));
    const SessionId id = w->id();
    ASSERT_TRUE(w->commit());

    ASSERT_TRUE(f.worker->fetch_blob(10, fetch(id, "panorama.png", 0)));
    ASSERT_TRUE(f.host.wait_replies(1));
    ASSERT_TRUE(f.worker->wait_idle(5s));
    auto replies = f.host.replies();
    ASSERT_EQ(replies.size(), 1U);
    EXPECT_EQ(replies[0].result, hid::ResultCode::kOk);
    auto info = hid::decode_fetch_blob_reply(replies[0].payload_bytes());
    ASSERT_TRUE(info);
    EXPECT_EQ(info->total_length, 5000U);
    EXPECT_EQ(info->crc32, protocol::crc32(bytes_of(data)));
    hid::BlobReceiver receiver;
    receiver.begin(*info);
    std::string received;
    auto chunks = f.host.chunks();
    ASSERT_EQ(chunks.size(), (5000U + 54U) / 55U);  // 55 blob bytes per 64-byte report
    for (std::size_t i = 0; i < chunks.size(); ++i) {
        EXPECT_EQ(chunks[i].blob_id, info->blob_id);
        EXPECT_EQ(chunks[i].length, i + 1 < chunks.size() ? 55U : 5000U % 55U);
        const auto outcome = receiver.accept(chunks[i]);
        EXPECT_EQ(outcome, i + 1 < chunks.size() ? hid::BlobReceiver::Outcome::kAppended
                                                 : hid::BlobReceiver::Outcome::kComplete);
        received.append(chunks[i].data.begin(), chunks[i].data.begin() + chunks[i].length);
    }
    EXPECT_EQ(received, data);

    // Resume from 1234: the same whole-blob length and CRC, chunks from there on.
    f.host.clear();
    ASSERT_TRUE(f.worker->fetch_blob(11, fetch(id, "panorama.png", 1234)));
    ASSERT_TRUE(f.host.wait_replies(1));
    ASSERT_TRUE(f.worker->wait_idle(5s));
    auto again = hid::decode_fetch_blob_reply(f.host.replies()[0].payload_bytes());
    ASSERT_TRUE(again);
    EXPECT_NE(again->blob_id, info->blob_id);
    EXPECT_EQ(again->total_length, info->total_length);
    EXPECT_EQ(again->crc32, info->crc32);
    chunks = f.host.chunks();
    ASSERT_FALSE(chunks.empty());
    EXPECT_EQ(chunks.front().offset, 1234U);
    std::string tail;
    for (const auto& c : chunks) tail.append(c.data.begin(), c.data.begin() + c.length);
    EXPECT_EQ(tail, data.substr(1234));
    EXPECT_EQ(f.worker->stats().blob_transfers_aborted, 0U);
}

TEST(StorageHost, UnknownSessionOrFileAndTheOpenSessionAreNotFound) {
    WorkerFixture f(hid::ReportSize::kFullSpeed);
    const SessionId stored = make_sessions(f.store, 1)[0];
    const SessionId open = f.begin();
    ASSERT_NE(open, 0U);
    ASSERT_TRUE(f.worker->append_record("tracks.csv", "1\n"));
    ASSERT_TRUE(f.worker->fetch_blob(1, fetch(999, "data.bin", 0)));
    ASSERT_TRUE(f.worker->fetch_blob(2, fetch(stored, "nope.bin", 0)));
    ASSERT_TRUE(f.worker->fetch_blob(3, fetch(open, "tracks.csv", 0)));
    ASSERT_TRUE(f.worker->fetch_blob(4, fetch(stored, "data.bin", 11)));  // the file has 10 bytes
    ASSERT_TRUE(f.host.wait_replies(4));
    ASSERT_TRUE(f.worker->wait_idle(2s));
    const auto replies = f.host.replies();
    ASSERT_EQ(replies.size(), 4U);
    const hid::ResultCode expected[] = {hid::ResultCode::kNotFound, hid::ResultCode::kNotFound,
                                        hid::ResultCode::kNotFound, hid::ResultCode::kBadArgument};
    for (std::size_t i = 0; i < 4; ++i) {
        EXPECT_EQ(replies[i].request_id, i + 1);
        EXPECT_EQ(replies[i].opcode, hid::Opcode::kFetchBlob);
        EXPECT_EQ(replies[i].result, expected[i]) << i;
        EXPECT_EQ(replies[i].payload_length, 0);
    }
    EXPECT_TRUE(f.host.chunks().empty());
}

TEST(StorageHost, DeleteIsBusyForTheOpenSessionThenOkThenNotFound) {
    WorkerFixture f(hid::ReportSize::kFullSpeed);
    const SessionId stored = make_sessions(f.store, 1)[0];
    const SessionId open = f.begin();
    ASSERT_NE(open, 0U);
    ASSERT_TRUE(f.worker->delete_session(1, open));
    ASSERT_TRUE(f.worker->delete_session(2, stored));
    ASSERT_TRUE(f.worker->delete_session(3, stored));
    ASSERT_TRUE(f.host.wait_replies(3));
    const auto replies = f.host.replies();
    ASSERT_EQ(replies.size(), 3U);
    EXPECT_EQ(replies[0].result, hid::ResultCode::kBusy);
    EXPECT_EQ(replies[1].result, hid::ResultCode::kOk);
    EXPECT_EQ(replies[2].result, hid::ResultCode::kNotFound);
    for (const auto& r : replies) EXPECT_EQ(r.opcode, hid::Opcode::kDeleteSession);
    EXPECT_EQ(f.store.session_count(), 0U);
    EXPECT_EQ(f.worker->open_session(), std::optional<SessionId>(open));
}

TEST(StorageHost, AHostThatStopsReadingAbortsTheTransferAndCanResume) {
    WorkerFixture f(hid::ReportSize::kFullSpeed);
    auto w = f.store.begin_session(SessionKind::kScan, nlohmann::json::object());
    ASSERT_TRUE(w);
    const std::string data = pseudo_random(1000, 3);
    ASSERT_TRUE(w->write_file("angles.csv", bytes_of(data)));
    const SessionId id = w->id();
    ASSERT_TRUE(w->commit());
    f.host.accept_only(3);
    ASSERT_TRUE(f.worker->fetch_blob(1, fetch(id, "angles.csv", 0)));
    ASSERT_TRUE(f.host.wait_replies(1));
    ASSERT_TRUE(f.worker->wait_idle(2s));
    EXPECT_EQ(f.host.chunks().size(), 3U);
    EXPECT_EQ(f.host.chunks_refused(), 1U);  // aborted at the first refusal, not retried
    StorageStats s = f.worker->stats();
    EXPECT_EQ(s.blob_transfers_aborted, 1U);
    EXPECT_EQ(s.blob_chunks_sent, 3U);

    f.host.accept_only(1000);
    ASSERT_TRUE(f.worker->fetch_blob(2, fetch(id, "angles.csv", 3 * 55)));
    ASSERT_TRUE(f.host.wait_replies(2));
    ASSERT_TRUE(f.worker->wait_idle(2s));
    std::string received;
    for (const auto& c : f.host.chunks()) received.append(c.data.begin(), c.data.begin() + c.length);
    EXPECT_EQ(received, data);
    s = f.worker->stats();
    EXPECT_EQ(s.blob_transfers_aborted, 1U);
    EXPECT_EQ(s.blob_chunks_sent, (1000U + 54U) / 55U);
}

TEST(StorageHost, ANewFetchAbortsTheRunningOne) {
    WorkerFixture f(hid::ReportSize::kFullSpeed);
    const SessionId id = commit_session(f.store, 2000, 5);
    f.host.hold_at_chunk(2);
    ASSERT_TRUE(f.worker->fetch_blob(1, fetch(id, "data.bin", 0)));
    ASSERT_TRUE(f.host.wait_held());
    ASSERT_TRUE(f.worker->fetch_blob(2, fetch(id, "data.bin", 0)));
    f.host.release();
    ASSERT_TRUE(f.host.wait_replies(2));
    ASSERT_TRUE(f.worker->wait_idle(2s));
    const auto replies = f.host.replies();
    auto first = hid::decode_fetch_blob_reply(replies[0].payload_bytes());
    auto second = hid::decode_fetch_blob_reply(replies[1].payload_bytes());
    ASSERT_TRUE(first && second);
    std::size_t of_first = 0, of_second = 0;
    for (const auto& c : f.host.chunks()) (c.blob_id == first->blob_id ? of_first : of_second)++;
    EXPECT_EQ(of_first, 3U);  // chunks 0, 1 and the held one, then the transfer was replaced
    EXPECT_EQ(of_second, (2000U + 54U) / 55U);
    EXPECT_EQ(f.worker->stats().blob_transfers_aborted, 1U);
}

TEST(StorageHost, RecordsAreAppliedBetweenTheChunksOfALongFetch) {
    WorkerFixture f(hid::ReportSize::kFullSpeed);
    const SessionId stored = commit_session(f.store, 20000, 9);  // 364 chunks
    const SessionId open = f.begin();
    ASSERT_NE(open, 0U);
    f.host.hold_at_chunk(5);
    ASSERT_TRUE(f.worker->fetch_blob(1, fetch(stored, "data.bin", 0)));
    ASSERT_TRUE(f.host.wait_held());
    for (int i = 0; i < 20; ++i) ASSERT_TRUE(f.worker->append_record("tracks.csv", std::to_string(i) + "\n"));
    f.host.release_then_hold_at(7);  // chunks 5 and 6 go out, then the worker is held again
    ASSERT_TRUE(f.host.wait_held(2));
    EXPECT_EQ(f.worker->stats().records_appended, 20U);  // written before chunk 7, mid-transfer
    EXPECT_LT(f.host.chunks().size(), 364U);
    f.host.release();
    ASSERT_TRUE(f.worker->wait_idle(5s));
    EXPECT_EQ(f.host.chunks().size(), 364U);
}

}  // namespace
}  // namespace emask::firmware::daemon::test
