// Retention: by count and by bytes, oldest complete sessions first, never the
// newest or the session being written.
#include <gtest/gtest.h>

#include <filesystem>

#include "store_test_support.hpp"

namespace emask::firmware::test {
namespace {

std::vector<SessionId> ids_of(const SessionStore& store) {
    std::vector<SessionId> ids;
    for (const auto& s : store.list()) ids.push_back(s.id);
    return ids;
}

TEST(StoreRetention, ByCountRemovesExactlyTheOldest) {
    TempDir tmp;
    StoreLimits limits = open_limits();
    limits.max_sessions = 3;
    auto store = open_or_die(tmp.store(), limits);
    for (int i = 0; i < 3; ++i) commit_session(store, 10, static_cast<std::uint32_t>(i));
    EXPECT_EQ(store.session_count(), 3U);  // at the bound: nothing removed
    auto w = store.begin_session(SessionKind::kScan, nlohmann::json::object());
    ASSERT_TRUE(w);
    ASSERT_TRUE(w->write_file("data.bin", bytes_of("abc")));
    auto rep = w->commit();
    ASSERT_TRUE(rep);
    ASSERT_EQ(rep->retention.removed.size(), 1U);
    EXPECT_EQ(rep->retention.removed[0].id, 1U);
    EXPECT_EQ(rep->retention.removed[0].bytes, 10U);
    EXPECT_EQ(rep->retention.sessions_after, 3U);
    EXPECT_FALSE(rep->retention.over_limit);
    EXPECT_EQ(ids_of(store), (std::vector<SessionId>{4, 3, 2}));
    EXPECT_FALSE(std::filesystem::exists(session_dir(tmp.store(), 1)));
    commit_session(store, 10, 9);
    EXPECT_EQ(ids_of(store), (std::vector<SessionId>{5, 4, 3}));
}

TEST(StoreRetention, ByBytesRemovesExactlyEnoughOldestSessions) {
    TempDir tmp;
    StoreLimits limits = open_limits();
    limits.max_bytes = 1000;
    auto store = open_or_die(tmp.store(), limits);
    for (int i = 0; i < 3; ++i) commit_session(store, 300, static_cast<std::uint32_t>(i));
    EXPECT_EQ(store.stored_bytes(), 900U);
    commit_session(store, 100, 7);  // 1000: exactly at the bound, kept
    EXPECT_EQ(store.stored_bytes(), 1000U);
    EXPECT_EQ(store.session_count(), 4U);
    commit_session(store, 1, 8);  // 1001: one byte over removes session 1 only
    EXPECT_EQ(ids_of(store), (std::vector<SessionId>{5, 4, 3, 2}));
    EXPECT_EQ(store.stored_bytes(), 701U);
    auto w = store.begin_session(SessionKind::kScan, nlohmann::json::object());
    ASSERT_TRUE(w);
    ASSERT_TRUE(w->write_file("data.bin", bytes_of(pseudo_random(600, 3))));
    auto rep = w->commit();  // 1301: removing 2 (300) leaves 1001, so 3 goes too
    ASSERT_TRUE(rep);
    ASSERT_EQ(rep->retention.removed.size(), 2U);
    EXPECT_EQ(rep->retention.removed[0].id, 2U);
    EXPECT_EQ(rep->retention.removed[1].id, 3U);
    EXPECT_EQ(rep->retention.bytes_after, 701U);
    EXPECT_EQ(ids_of(store), (std::vector<SessionId>{6, 5, 4}));
}

TEST(StoreRetention, IncompleteSessionsGoAfterCompleteOnesAndTheNewestIsKept) {
    TempDir tmp;
    StoreLimits limits = open_limits();
    auto store = open_or_die(tmp.store(), limits);
    {
        auto w = store.begin_session(SessionKind::kTrack, nlohmann::json::object());
        ASSERT_TRUE(w->append("tracks.csv", bytes_of("1\n")));
        ASSERT_TRUE(w->abandon("fault"));
    }
    commit_session(store, 10, 1);  // 2
    commit_session(store, 10, 2);  // 3
    {
        limits.max_sessions = 2;
        auto limited = SessionStore::open(tmp.store(), limits);
        ASSERT_TRUE(limited);
        // Removes complete session 2, keeping the older incomplete 1.
        const auto& rep = limited->recovery_report().retention;
        ASSERT_EQ(rep.removed.size(), 1U);
        EXPECT_EQ(rep.removed[0].id, 2U);
        EXPECT_TRUE(rep.removed[0].complete);
        EXPECT_EQ(ids_of(*limited), (std::vector<SessionId>{3, 1}));
    }
    limits.max_sessions = 1;
    auto one = open_or_die(tmp.store(), limits);
    EXPECT_EQ(ids_of(one), (std::vector<SessionId>{3}));
    // A single session bigger than max_bytes is kept and reported.
    limits.max_sessions = 0;
    limits.max_bytes = 5;
    auto tiny = open_or_die(tmp.store(), limits);
    EXPECT_EQ(ids_of(tiny), (std::vector<SessionId>{3}));
    EXPECT_TRUE(tiny.recovery_report().retention.over_limit);
    EXPECT_TRUE(tiny.recovery_report().retention.removed.empty());
}

TEST(StoreRetention, NeverRemovesTheSessionBeingWritten) {
    TempDir tmp;
    StoreLimits limits = open_limits();
    limits.max_sessions = 1;
    auto store = open_or_die(tmp.store(), limits);
    commit_session(store, 10, 1);
    auto w = store.begin_session(SessionKind::kTrack, nlohmann::json::object());
    ASSERT_TRUE(w);
    ASSERT_TRUE(w->append("tracks.csv", bytes_of("1\n")));
    auto rep = store.enforce_retention();
    ASSERT_TRUE(rep);
    EXPECT_TRUE(rep->removed.empty());
    EXPECT_EQ(store.session_count(), 1U);
    EXPECT_TRUE(std::filesystem::exists(incoming_dir(tmp.store(), w->id()) + "/tracks.csv"));
    auto done = w->commit();
    ASSERT_TRUE(done);
    ASSERT_EQ(done->retention.removed.size(), 1U);
    EXPECT_EQ(done->retention.removed[0].id, 1U);
    EXPECT_EQ(ids_of(store), (std::vector<SessionId>{2}));
}

}  // namespace
}  // namespace emask::firmware::test
