// Crash recovery: kill -9 of a writing process, torn appendable files,
// interrupted write_file, a crash between manifest and rename, interrupted
// deletes and unreadable manifests.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>

#include "emask/protocol/crc32.hpp"
#include "store_test_support.hpp"

namespace emask::firmware::test {
namespace {

namespace fs = std::filesystem;
using What = RecoveryAction::What;

std::string track_line(int i) { return std::to_string(i) + ",12.5,-3.25,41\n"; }

// The child writes a tracking session like the daemon's storage thread, then
// a torn line (the first part of a write cut by the crash), reports "ready" and
// waits to be killed.
[[noreturn]] void child_writes_then_waits(const std::string& root, int ready_fd) {
    auto store = SessionStore::open(root, open_limits());
    if (!store) ::_exit(2);
    auto w = store->begin_session(SessionKind::kTrack, {{"spots", 3}});
    if (!w) ::_exit(3);
    for (int i = 0; i < 100; ++i)
        if (!w->append("tracks.csv", bytes_of(track_line(i)))) ::_exit(4);
    if (!w->write_file("metadata.json", bytes_of("{\"spots\":3}\n"))) ::_exit(5);
    const std::string path = incoming_dir(root, w->id()) + "/tracks.csv";
    const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND);
    if (fd < 0 || ::write(fd, "100,12.5,-3", 11) != 11) ::_exit(6);
    if (::write(ready_fd, "r", 1) != 1) ::_exit(7);
    for (;;) ::pause();
}

TEST(StoreRecovery, KillNineWhileAppendingKeepsEveryWholeLineAndRecordsTheTornTail) {
    TempDir tmp;
    int pipe_fds[2];
    ASSERT_EQ(::pipe(pipe_fds), 0);
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
        ::close(pipe_fds[0]);
        child_writes_then_waits(tmp.store(), pipe_fds[1]);
    }
    ::close(pipe_fds[1]);
    pollfd p{pipe_fds[0], POLLIN, 0};
    const int ready = ::poll(&p, 1, 20000);  // bounded wait for the child
    char c = 0;
    const bool got = ready == 1 && ::read(pipe_fds[0], &c, 1) == 1;
    ::kill(pid, SIGKILL);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ::close(pipe_fds[0]);
    ASSERT_TRUE(got) << "child did not get ready; exit status " << status;
    ASSERT_TRUE(WIFSIGNALED(status));
    EXPECT_EQ(WTERMSIG(status), SIGKILL);

    auto store = open_or_die(tmp.store(), open_limits());
    const auto& rec = store.recovery_report().recovery;
    ASSERT_EQ(rec.size(), 1U);
    EXPECT_EQ(rec[0].what, What::kRecoveredIncomplete);
    EXPECT_EQ(rec[0].id, 1U);
    EXPECT_NE(rec[0].detail.find("tracks.csv: dropped 11 torn bytes"), std::string::npos) << rec[0].detail;

    auto info = store.info(1);
    ASSERT_TRUE(info);
    EXPECT_FALSE(info->complete);
    EXPECT_EQ(info->kind, SessionKind::kTrack);
    EXPECT_EQ(info->metadata["spots"], 3);
    std::string expected;
    for (int i = 0; i < 100; ++i) expected += track_line(i);
    const StoredFile* tracks = info->find("tracks.csv");
    ASSERT_NE(tracks, nullptr);
    EXPECT_TRUE(tracks->appendable);
    EXPECT_EQ(tracks->truncated_bytes, 11U);
    EXPECT_EQ(tracks->size_bytes, expected.size());
    EXPECT_EQ(tracks->crc32, protocol::crc32(bytes_of(expected)));
    EXPECT_EQ(read_all(session_dir(tmp.store(), 1) + "/tracks.csv"), expected);
    ASSERT_NE(info->find("metadata.json"), nullptr);
    EXPECT_EQ(info->find("metadata.json")->truncated_bytes, 0U);
    EXPECT_TRUE(fs::is_empty(tmp.store() + "/.incoming"));
    auto v = store.verify(1);
    ASSERT_TRUE(v);
    EXPECT_TRUE(v->ok());
    // The manifest on disk says the same (a restart reads it, not the files).
    const auto manifest = nlohmann::json::parse(read_all(session_dir(tmp.store(), 1) + "/manifest.json"));
    EXPECT_EQ(manifest["state"], "incomplete");
    EXPECT_NE(manifest["incomplete_reason"].get<std::string>().find("no manifest"), std::string::npos);
    // Recovery is done once: a second open finds nothing to do.
    auto again = open_or_die(tmp.store(), open_limits());
    EXPECT_TRUE(again.recovery_report().recovery.empty());
    EXPECT_EQ(again.info(1)->files, info->files);
}

// The on-disk state a crash leaves, built by hand from docs/firmware-store.md.
void make_incoming(const std::string& root, SessionId id, bool with_header) {
    const std::string dir = incoming_dir(root, id);
    fs::create_directories(dir);
    if (with_header)
        write_all(
            dir + "/.session.json",
            R"({"format":"emask-session-header","session_id":)" + std::to_string(id) +
                R"(,"kind":"scan","created_unix_us":1700000000000000,"metadata":{"a":1},"appendable":["angles.csv"]})");
}

TEST(StoreRecovery, TornAppendableFileAndInterruptedWriteFileAreKeptAndMarked) {
    TempDir tmp;
    fs::create_directories(tmp.store());
    make_incoming(tmp.store(), 7, true);
    const std::string dir = incoming_dir(tmp.store(), 7);
    write_all(dir + "/angles.csv", "0,0.0\n1,0.5\n2,1.");  // torn after two lines
    write_all(dir + "/panorama.png.tmp", "\x89PNG partial");
    write_all(dir + "/metadata.json", "{}\n");
    write_all(dir + "/.manifest.json.tmp", "{\"half");  // store-internal: not data

    auto store = open_or_die(tmp.store(), open_limits());
    auto info = store.info(7);
    ASSERT_TRUE(info);
    EXPECT_FALSE(info->complete);
    EXPECT_EQ(info->created_unix_us, 1700000000000000ULL);
    EXPECT_EQ(info->metadata["a"], 1);
    ASSERT_EQ(info->files.size(), 3U);
    const StoredFile* angles = info->find("angles.csv");
    ASSERT_NE(angles, nullptr);
    EXPECT_EQ(angles->size_bytes, 12U);
    EXPECT_EQ(angles->truncated_bytes, 4U);
    EXPECT_EQ(angles->crc32, protocol::crc32(bytes_of("0,0.0\n1,0.5\n")));
    const StoredFile* partial = info->find("panorama.png.tmp");
    ASSERT_NE(partial, nullptr);
    EXPECT_TRUE(partial->partial);
    EXPECT_EQ(partial->size_bytes, 12U);
    EXPECT_FALSE(info->find("metadata.json")->partial);
    EXPECT_EQ(read_all(session_dir(tmp.store(), 7) + "/panorama.png.tmp"), "\x89PNG partial");
    EXPECT_FALSE(fs::exists(session_dir(tmp.store(), 7) + "/.manifest.json.tmp"));
    EXPECT_FALSE(fs::exists(session_dir(tmp.store(), 7) + "/.session.json"));
    EXPECT_EQ(mode_of(session_dir(tmp.store(), 7) + "/manifest.json"), 0600U);
    // The next id continues after the recovered one.
    EXPECT_EQ(commit_session(store, 1, 1), 8U);
}

TEST(StoreRecovery, EmptyIncomingWithoutHeaderIsRemovedButAHeaderOnlySessionIsKept) {
    TempDir tmp;
    fs::create_directories(tmp.store());
    make_incoming(tmp.store(), 3, false);
    make_incoming(tmp.store(), 4, true);
    auto store = open_or_die(tmp.store(), open_limits());
    const auto& rec = store.recovery_report().recovery;
    ASSERT_EQ(rec.size(), 2U);
    EXPECT_EQ(rec[0].what, What::kRemovedEmpty);
    EXPECT_EQ(rec[0].id, 3U);
    EXPECT_EQ(rec[1].what, What::kRecoveredIncomplete);
    EXPECT_EQ(rec[1].id, 4U);
    EXPECT_FALSE(store.info(3));
    ASSERT_TRUE(store.info(4));
    EXPECT_TRUE(store.info(4)->files.empty());
}

// Commit a session, then move it back into .incoming with its manifest: the
// state of a crash after the manifest was written and before the rename.
SessionId commit_then_unrename(const std::string& root, std::string& png) {
    auto store = open_or_die(root, open_limits());
    auto w = store.begin_session(SessionKind::kScan, {{"x", 2}});
    png = pseudo_random(4000, 3);
    EXPECT_TRUE(w->write_file("panorama.png", bytes_of(png)));
    EXPECT_TRUE(w->append("angles.csv", bytes_of("0,0\n")));
    const SessionId id = w->id();
    EXPECT_TRUE(w->commit());
    fs::rename(session_dir(root, id), incoming_dir(root, id));
    return id;
}

TEST(StoreRecovery, CrashBetweenManifestAndRenameIsRolledForwardWhenFilesVerify) {
    TempDir tmp;
    std::string png;
    const SessionId id = commit_then_unrename(tmp.store(), png);
    auto store = open_or_die(tmp.store(), open_limits());
    const auto& rec = store.recovery_report().recovery;
    ASSERT_EQ(rec.size(), 1U);
    EXPECT_EQ(rec[0].what, What::kRolledForward);
    auto info = store.info(id);
    ASSERT_TRUE(info);
    EXPECT_TRUE(info->complete);
    EXPECT_EQ(info->find("panorama.png")->crc32, protocol::crc32(bytes_of(png)));
    EXPECT_TRUE(store.verify(id)->ok());
    EXPECT_TRUE(fs::is_empty(tmp.store() + "/.incoming"));
}

TEST(StoreRecovery, CrashBetweenManifestAndRenameWithADifferingFileBecomesIncomplete) {
    TempDir tmp;
    std::string png;
    const SessionId id = commit_then_unrename(tmp.store(), png);
    png[100] = static_cast<char>(png[100] ^ 0x5A);  // e.g. a block lost in the power cut
    write_all(incoming_dir(tmp.store(), id) + "/panorama.png", png);
    auto store = open_or_die(tmp.store(), open_limits());
    auto info = store.info(id);
    ASSERT_TRUE(info);
    EXPECT_FALSE(info->complete);
    EXPECT_NE(info->incomplete_reason.find("panorama.png differs from the manifest"), std::string::npos)
        << info->incomplete_reason;
    // The recorded CRC is that of the bytes actually kept.
    EXPECT_EQ(info->find("panorama.png")->crc32, protocol::crc32(bytes_of(png)));
    // Kind, metadata and which files are appendable come from the manifest
    // the interrupted commit left (the header was already removed).
    EXPECT_EQ(info->metadata["x"], 2);
    EXPECT_EQ(info->incomplete_reason.find("kind guessed"), std::string::npos);
    EXPECT_TRUE(info->find("angles.csv")->appendable);
    EXPECT_TRUE(store.verify(id)->ok());
}

TEST(StoreRecovery, TornManifestInIncomingBecomesIncomplete) {
    TempDir tmp;
    std::string png;
    const SessionId id = commit_then_unrename(tmp.store(), png);
    const std::string manifest = incoming_dir(tmp.store(), id) + "/manifest.json";
    const std::string text = read_all(manifest);
    write_all(manifest, text.substr(0, text.size() / 2));
    auto store = open_or_die(tmp.store(), open_limits());
    auto info = store.info(id);
    ASSERT_TRUE(info);
    EXPECT_FALSE(info->complete);
    EXPECT_NE(info->incomplete_reason.find("manifest unusable: not valid JSON"), std::string::npos)
        << info->incomplete_reason;
    EXPECT_EQ(info->find("panorama.png")->size_bytes, 4000U);
}

TEST(StoreRecovery, UnreadableStoredManifestIsRebuiltAsIncomplete) {
    TempDir tmp;
    SessionId id = 0;
    {
        auto store = open_or_die(tmp.store(), open_limits());
        id = commit_session(store, 321, 9);
    }
    write_all(session_dir(tmp.store(), id) + "/manifest.json",
              R"({"format":"emask-session-manifest","format_version":1,"session_id":"x"})");
    auto store = open_or_die(tmp.store(), open_limits());
    const auto& rec = store.recovery_report().recovery;
    ASSERT_EQ(rec.size(), 1U);
    EXPECT_EQ(rec[0].what, What::kRebuiltManifest);
    EXPECT_NE(rec[0].detail.find("session_id"), std::string::npos) << rec[0].detail;
    auto info = store.info(id);
    ASSERT_TRUE(info);
    EXPECT_FALSE(info->complete);
    EXPECT_EQ(info->find("data.bin")->size_bytes, 321U);
    EXPECT_EQ(info->find("data.bin")->crc32, protocol::crc32(bytes_of(pseudo_random(321, 9))));
}

TEST(StoreRecovery, InterruptedDeleteIsFinished) {
    TempDir tmp;
    SessionId keep = 0, gone = 0;
    {
        auto store = open_or_die(tmp.store(), open_limits());
        gone = commit_session(store, 50, 1);
        keep = commit_session(store, 50, 2);
    }
    // remove() renames into .trash first; a crash before the unlinks leaves this.
    fs::rename(session_dir(tmp.store(), gone),
               tmp.store() + "/.trash/" + fs::path(session_dir(tmp.store(), gone)).filename().string());
    auto store = open_or_die(tmp.store(), open_limits());
    const auto& rec = store.recovery_report().recovery;
    ASSERT_EQ(rec.size(), 1U);
    EXPECT_EQ(rec[0].what, What::kFinishedDelete);
    EXPECT_EQ(rec[0].id, gone);
    EXPECT_TRUE(fs::is_empty(tmp.store() + "/.trash"));
    EXPECT_FALSE(store.info(gone));
    EXPECT_TRUE(store.info(keep));
}

}  // namespace
}  // namespace emask::firmware::test
