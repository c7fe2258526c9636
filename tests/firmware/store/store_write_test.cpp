// Writing and committing sessions: manifest content, CRCs, modes, append
// cadence, and the writer's refusals.
#include <gtest/gtest.h>

#include <filesystem>

#include "emask/protocol/crc32.hpp"
#include "store_test_support.hpp"

namespace emask::firmware::test {
namespace {

TEST(StoreWrite, CommitWritesManifestWithCrcsSizesAndPrivateModes) {
    TempDir tmp;
    auto store = open_or_die(tmp.store(), open_limits());
    auto w = store.begin_session(SessionKind::kScan, {{"operator", "test"}});
    ASSERT_TRUE(w) << w.error().message();
    const SessionId id = w->id();
    EXPECT_EQ(id, 1U);
    // "123456789" has the published CRC-32 check value 0xCBF43926.
    ASSERT_TRUE(w->write_file("angles.csv", bytes_of("123456789")));
    const std::string png = pseudo_random(5000, 7), mask = pseudo_random(3000, 8);
    ASSERT_TRUE(w->write_file("panorama.png", bytes_of(png)));
    ASSERT_TRUE(w->write_file("panorama_mask.png", bytes_of(mask)));
    ASSERT_TRUE(w->write_file("metadata.json", bytes_of("{}\n")));
    EXPECT_EQ(w->bytes_written(), 9U + 5000U + 3000U + 3U);
    auto rep = w->commit();
    ASSERT_TRUE(rep) << rep.error().message();
    EXPECT_TRUE(rep->retention.removed.empty());

    const std::string dir = session_dir(tmp.store(), id);
    const auto manifest = nlohmann::json::parse(read_all(dir + "/manifest.json"));
    EXPECT_EQ(manifest["format"], "emask-session-manifest");
    EXPECT_EQ(manifest["format_version"], 1);
    EXPECT_EQ(manifest["session_id"], id);
    EXPECT_EQ(manifest["kind"], "scan");
    EXPECT_EQ(manifest["state"], "complete");
    EXPECT_EQ(manifest["incomplete_reason"], "");
    EXPECT_EQ(manifest["metadata"]["operator"], "test");
    EXPECT_LE(manifest["created_unix_us"].get<std::uint64_t>(),
              manifest["ended_unix_us"].get<std::uint64_t>());
    const auto& files = manifest["files"];
    ASSERT_EQ(files.size(), 4U);
    EXPECT_EQ(files[0]["name"], "angles.csv");  // sorted by name
    EXPECT_EQ(files[0]["size_bytes"], 9);
    EXPECT_EQ(files[0]["crc32"], 0xCBF43926U);
    EXPECT_EQ(files[1]["name"], "metadata.json");
    EXPECT_EQ(files[2]["name"], "panorama.png");
    EXPECT_EQ(files[2]["size_bytes"], 5000);
    EXPECT_EQ(files[2]["crc32"], protocol::crc32(bytes_of(png)));
    EXPECT_EQ(files[3]["name"], "panorama_mask.png");
    EXPECT_EQ(files[3]["crc32"], protocol::crc32(bytes_of(mask)));
    EXPECT_EQ(files[3]["appendable"], false);
    EXPECT_EQ(files[3]["truncated_bytes"], 0);
    EXPECT_EQ(files[3]["partial"], false);

    EXPECT_EQ(mode_of(tmp.store()), 0700U);
    EXPECT_EQ(mode_of(dir), 0700U);
    for (const char* f :
         {"manifest.json", "angles.csv", "panorama.png", "panorama_mask.png", "metadata.json"})
        EXPECT_EQ(mode_of(dir + "/" + f), 0600U) << f;
    EXPECT_EQ(read_all(dir + "/panorama.png"), png);
    // Nothing is left in .incoming and no store-internal file in the session.
    EXPECT_TRUE(std::filesystem::is_empty(tmp.store() + "/.incoming"));
    EXPECT_FALSE(std::filesystem::exists(dir + "/.session.json"));

    const auto list = store.list();
    ASSERT_EQ(list.size(), 1U);
    const auto entry = to_session_entry(list[0]);
    EXPECT_EQ(entry.session_id, id);
    EXPECT_TRUE(entry.complete);
    EXPECT_EQ(entry.kind, SessionKind::kScan);
    EXPECT_EQ(entry.total_bytes, 8012U);
    EXPECT_EQ(entry.file_count, 4U);
    auto v = store.verify(id);
    ASSERT_TRUE(v);
    EXPECT_TRUE(v->ok());
}

TEST(StoreWrite, ManifestSurvivesReopen) {
    TempDir tmp;
    SessionInfo committed;
    {
        auto store = open_or_die(tmp.store(), open_limits());
        auto w = store.begin_session(SessionKind::kTrack, {{"k", 1}});
        ASSERT_TRUE(w);
        ASSERT_TRUE(w->append("tracks.csv", bytes_of("0,1,2\n")));
        ASSERT_TRUE(w->write_file("metadata.json", bytes_of("{}")));
        auto rep = w->commit();
        ASSERT_TRUE(rep);
        committed = rep->session;
    }
    auto store = open_or_die(tmp.store(), open_limits());
    EXPECT_TRUE(store.recovery_report().recovery.empty());
    auto info = store.info(committed.id);
    ASSERT_TRUE(info);
    EXPECT_EQ(info->files, committed.files);
    EXPECT_EQ(info->kind, SessionKind::kTrack);
    EXPECT_EQ(info->metadata, committed.metadata);
    EXPECT_EQ(info->created_unix_us, committed.created_unix_us);
    ASSERT_NE(info->find("tracks.csv"), nullptr);
    EXPECT_TRUE(info->find("tracks.csv")->appendable);
}

TEST(StoreWrite, AppendSyncCadenceByBytes) {
    TempDir tmp;
    StoreLimits limits = open_limits();
    limits.append_sync_bytes = 100;
    limits.append_sync_interval_ms = 3600 * 1000;  // time never triggers here
    auto store = open_or_die(tmp.store(), limits);
    auto w = store.begin_session(SessionKind::kTrack, nlohmann::json::object());
    ASSERT_TRUE(w);
    std::string expected;
    for (int i = 0; i < 25; ++i) {
        const std::string line = "frame," + std::to_string(i % 10) + ",x\n";  // 10 bytes
        ASSERT_EQ(line.size(), 10U);
        ASSERT_TRUE(w->append("tracks.csv", bytes_of(line)));
        expected += line;
        // The bytes are in the file (page cache) as soon as append returns.
        EXPECT_EQ(read_all(incoming_dir(tmp.store(), w->id()) + "/tracks.csv"), expected);
    }
    EXPECT_EQ(w->append_sync_count(), 2U);  // at 100 and 200 bytes, not at 250
    ASSERT_TRUE(w->sync());
    EXPECT_EQ(w->append_sync_count(), 3U);
    ASSERT_TRUE(w->sync());  // nothing unsynced: no extra fsync
    EXPECT_EQ(w->append_sync_count(), 3U);
    auto rep = w->commit();
    ASSERT_TRUE(rep);
    EXPECT_EQ(rep->session.files.at(0).crc32, protocol::crc32(bytes_of(expected)));
}

TEST(StoreWrite, AppendSyncCadenceZeroSyncsEveryAppend) {
    TempDir tmp;
    StoreLimits limits = open_limits();
    limits.append_sync_bytes = 0;
    auto store = open_or_die(tmp.store(), limits);
    auto w = store.begin_session(SessionKind::kTrack, nlohmann::json::object());
    ASSERT_TRUE(w);
    for (int i = 0; i < 7; ++i) ASSERT_TRUE(w->append("tracks.csv", bytes_of("a\n")));
    EXPECT_EQ(w->append_sync_count(), 7U);
}

TEST(StoreWrite, WriterRefusesBadCalls) {
    TempDir tmp;
    auto store = open_or_die(tmp.store(), open_limits());
    EXPECT_EQ(store.begin_session(SessionKind::kScan, nlohmann::json::array()).error().code,
              StoreErrorCode::kInvalidArgument);
    auto w = store.begin_session(SessionKind::kScan, nlohmann::json::object());
    ASSERT_TRUE(w);
    const SessionId id = w->id();
    // A second session while one is being written.
    auto second = store.begin_session(SessionKind::kScan, nlohmann::json::object());
    ASSERT_FALSE(second);
    EXPECT_EQ(second.error().code, StoreErrorCode::kBusy);
    for (const char* bad :
         {"", "a/b", "../x", ".hidden", "manifest.json", "x.tmp", "abcdefghijabcdefghijabcdefghi"})
        EXPECT_EQ(w->write_file(bad, bytes_of("x")).error().code, StoreErrorCode::kBadName) << bad;
    // 28 chars is the writer's maximum.
    EXPECT_TRUE(w->write_file("abcdefghijabcdefghijabcdefgh", bytes_of("x")));
    EXPECT_EQ(w->write_file("abcdefghijabcdefghijabcdefgh", bytes_of("y")).error().code,
              StoreErrorCode::kBadName);
    auto no_newline = w->append("tracks.csv", bytes_of("1,2"));
    ASSERT_FALSE(no_newline);
    EXPECT_EQ(no_newline.error().code, StoreErrorCode::kInvalidArgument);
    EXPECT_NE(no_newline.error().message().find("session " + std::to_string(id)), std::string::npos);
    EXPECT_NE(no_newline.error().message().find("tracks.csv"), std::string::npos);
    EXPECT_EQ(w->append("abcdefghijabcdefghijabcdefgh", bytes_of("z\n")).error().code,
              StoreErrorCode::kBadName);
    // The session being written cannot be deleted or fetched.
    EXPECT_EQ(store.remove(id).error().code, StoreErrorCode::kBusy);
    EXPECT_EQ(store.file_info(id, "a").error().code, StoreErrorCode::kNotFound);
    ASSERT_TRUE(w->commit());
    EXPECT_EQ(w->commit().error().code, StoreErrorCode::kClosed);
    EXPECT_EQ(w->append("t.csv", bytes_of("a\n")).error().code, StoreErrorCode::kClosed);
}

TEST(StoreWrite, AbandonAndDestructionKeepDataAsIncomplete) {
    TempDir tmp;
    auto store = open_or_die(tmp.store(), open_limits());
    SessionId abandoned = 0, dropped = 0;
    {
        auto w = store.begin_session(SessionKind::kScan, nlohmann::json::object());
        ASSERT_TRUE(w);
        abandoned = w->id();
        ASSERT_TRUE(w->write_file("angles.csv", bytes_of("1\n")));
        auto info = w->abandon("turntable fault");
        ASSERT_TRUE(info) << info.error().message();
        EXPECT_FALSE(info->complete);
        EXPECT_EQ(info->incomplete_reason, "turntable fault");
    }
    {
        auto w = store.begin_session(SessionKind::kTrack, nlohmann::json::object());
        ASSERT_TRUE(w);
        dropped = w->id();
        ASSERT_TRUE(w->append("tracks.csv", bytes_of("1\n2\n")));
    }  // destroyed without commit
    const auto list = store.list();
    ASSERT_EQ(list.size(), 2U);
    EXPECT_EQ(list[0].id, dropped);  // newest first
    EXPECT_EQ(list[1].id, abandoned);
    EXPECT_FALSE(list[0].complete);
    EXPECT_EQ(list[0].incomplete_reason, "writer destroyed before commit");
    EXPECT_EQ(list[0].files.at(0).size_bytes, 4U);
    EXPECT_EQ(read_all(session_dir(tmp.store(), abandoned) + "/angles.csv"), "1\n");
    // A new session can start once the previous one ended.
    EXPECT_TRUE(store.begin_session(SessionKind::kScan, nlohmann::json::object()));
}

TEST(StoreWrite, IdsAreNeverReusedAfterDeleteAndReopen) {
    TempDir tmp;
    {
        auto store = open_or_die(tmp.store(), open_limits());
        EXPECT_EQ(commit_session(store, 10, 1), 1U);
        EXPECT_EQ(commit_session(store, 10, 2), 2U);
        ASSERT_TRUE(store.remove(2));
        ASSERT_TRUE(store.remove(1));
    }
    auto store = open_or_die(tmp.store(), open_limits());
    EXPECT_EQ(store.session_count(), 0U);
    EXPECT_EQ(commit_session(store, 10, 3), 3U);
}

TEST(StoreWrite, BeginRefusesWhenFreeSpaceIsBelowTheMinimum) {
    TempDir tmp;
    StoreLimits limits = open_limits();
    limits.min_free_bytes = ~0ULL;  // no file system has this much free
    auto store = open_or_die(tmp.store(), limits);
    auto w = store.begin_session(SessionKind::kScan, nlohmann::json::object());
    ASSERT_FALSE(w);
    EXPECT_EQ(w.error().code, StoreErrorCode::kNoSpace);
    EXPECT_NE(w.error().message().find(tmp.store()), std::string::npos);
    EXPECT_TRUE(std::filesystem::is_empty(tmp.store() + "/.incoming"));
}

}  // namespace
}  // namespace emask::firmware::test
