// fetch-blob reads: chunked, resumable at any offset, each chunk's CRC;
// name safety; corruption detection; delete-session; disk full.
#include <gtest/gtest.h>
#include <sys/mount.h>

#include <array>
#include <filesystem>

#include "emask/protocol/crc32.hpp"
#include "emask/protocol/hid/blob_receiver.hpp"
#include "store_test_support.hpp"

namespace emask::firmware::test {
namespace {

namespace fs = std::filesystem;
constexpr std::size_t kChunk = 1015;  // blob bytes per BlobChunk at 1024-byte reports (protocol §1.10)

struct Fixture {
    TempDir tmp;
    SessionStore store = open_or_die(tmp.store(), open_limits());
    std::string png = pseudo_random(10000, 42);
    SessionId id = 0;
    Fixture() {
        auto w = store.begin_session(SessionKind::kScan, nlohmann::json::object());
        if (!w || !w->write_file("panorama.png", bytes_of(png)) ||
            !w->write_file("angles.csv", bytes_of("0,0\n")))
            throw std::runtime_error("setup failed");
        id = w->id();
        if (!w->commit()) throw std::runtime_error("commit failed");
    }
};

TEST(StoreFetch, ChunkedReadReproducesTheFileAndEachChunkCrcMatches) {
    Fixture f;
    auto fi = f.store.file_info(f.id, "panorama.png");
    ASSERT_TRUE(fi);
    EXPECT_EQ(fi->size_bytes, 10000U);
    EXPECT_EQ(fi->crc32, protocol::crc32(bytes_of(f.png)));
    std::array<std::uint8_t, kChunk> buf{};
    std::string got;
    std::size_t chunks = 0;
    for (;;) {
        auto c = f.store.read_chunk(f.id, "panorama.png", got.size(), buf);
        ASSERT_TRUE(c) << c.error().message();
        if (c->length == 0) break;
        EXPECT_EQ(c->crc32, protocol::crc32({buf.data(), c->length}));
        got.append(reinterpret_cast<const char*>(buf.data()), c->length);
        ++chunks;
    }
    EXPECT_EQ(chunks, 10U);  // ceil(10000 / 1015)
    EXPECT_EQ(got, f.png);
}

TEST(StoreFetch, ReadResumesAtArbitraryOffsets) {
    Fixture f;
    std::array<std::uint8_t, kChunk> buf{};
    for (const std::uint64_t offset : {0ULL, 1ULL, 1014ULL, 1015ULL, 1016ULL, 4999ULL, 9000ULL, 9999ULL}) {
        std::string tail;
        while (offset + tail.size() < 10000) {
            auto c = f.store.read_chunk(f.id, "panorama.png", offset + tail.size(), buf);
            ASSERT_TRUE(c);
            ASSERT_GT(c->length, 0U);
            EXPECT_EQ(c->crc32, protocol::crc32({buf.data(), c->length}));
            tail.append(reinterpret_cast<const char*>(buf.data()), c->length);
        }
        EXPECT_EQ(tail, f.png.substr(offset)) << "offset " << offset;
    }
    auto end = f.store.read_chunk(f.id, "panorama.png", 10000, buf);
    ASSERT_TRUE(end);
    EXPECT_EQ(end->length, 0U);
    auto past = f.store.read_chunk(f.id, "panorama.png", 10001, buf);
    ASSERT_FALSE(past);
    EXPECT_EQ(past.error().code, StoreErrorCode::kOutOfRange);
    EXPECT_EQ(to_result_code(past.error().code), protocol::hid::ResultCode::kBadArgument);
}

// The host side (protocol BlobReceiver) completes a transfer that lost a
// chunk and resumed from resume_offset().
TEST(StoreFetch, BlobReceiverCompletesAResumedTransfer) {
    Fixture f;
    auto fi = f.store.file_info(f.id, "panorama.png");
    ASSERT_TRUE(fi);
    const protocol::hid::FetchBlobReply reply{1, static_cast<std::uint32_t>(fi->size_bytes), fi->crc32};
    protocol::hid::BlobReceiver rx;
    rx.begin(reply);
    std::string received;
    std::uint64_t offset = 0;
    bool dropped_one = false, completed = false;
    for (int guard = 0; guard < 100 && !completed; ++guard) {
        protocol::hid::BlobChunk chunk;
        chunk.blob_id = 1;
        chunk.offset = static_cast<std::uint32_t>(offset);
        auto c = f.store.read_chunk(f.id, "panorama.png", offset,
                                    protocol::MutableByteSpan(chunk.data.data(), kChunk));
        ASSERT_TRUE(c);
        chunk.length = static_cast<std::uint16_t>(c->length);
        offset += c->length;
        if (!dropped_one && chunk.offset == 3 * kChunk) {
            dropped_one = true;  // lost on the bus
            continue;
        }
        switch (rx.accept(chunk)) {
            case protocol::hid::BlobReceiver::Outcome::kAppended:
                received.append(reinterpret_cast<const char*>(chunk.data.data()), chunk.length);
                break;
            case protocol::hid::BlobReceiver::Outcome::kComplete:
                received.append(reinterpret_cast<const char*>(chunk.data.data()), chunk.length);
                completed = true;
                break;
            case protocol::hid::BlobReceiver::Outcome::kGap:
                // fetch-blob(resume_offset): same length and CRC, so resume.
                ASSERT_TRUE(rx.resume(reply));
                offset = rx.resume_offset();
                break;
            default: FAIL() << "unexpected outcome at offset " << chunk.offset;
        }
    }
    EXPECT_TRUE(dropped_one);
    EXPECT_TRUE(completed);
    EXPECT_EQ(received, f.png);
}

TEST(StoreFetch, BadAndUnknownNamesAreRefused) {
    Fixture f;
    for (const char* bad : {"../etc/passwd", "a/b", "", "..", ".", ".session.json", "/etc/passwd",
                            "abcdefghijabcdefghijabcdefghijabc"}) {
        auto r = f.store.file_info(f.id, bad);
        ASSERT_FALSE(r) << bad;
        EXPECT_EQ(r.error().code, StoreErrorCode::kBadName) << bad;
        std::array<std::uint8_t, 16> buf{};
        EXPECT_EQ(f.store.read_chunk(f.id, bad, 0, buf).error().code, StoreErrorCode::kBadName) << bad;
    }
    // Valid names that are not files of the session, including the manifest.
    for (const char* unknown : {"unknown.png", "manifest.json", "tracks.csv"}) {
        auto r = f.store.file_info(f.id, unknown);
        ASSERT_FALSE(r) << unknown;
        EXPECT_EQ(r.error().code, StoreErrorCode::kNotFound) << unknown;
        EXPECT_NE(r.error().message().find(unknown), std::string::npos);
        EXPECT_NE(r.error().message().find("session " + std::to_string(f.id)), std::string::npos);
    }
    auto no_session = f.store.file_info(999, "panorama.png");
    ASSERT_FALSE(no_session);
    EXPECT_EQ(no_session.error().code, StoreErrorCode::kNotFound);
    EXPECT_EQ(to_result_code(no_session.error().code), protocol::hid::ResultCode::kNotFound);
    EXPECT_NE(no_session.error().message().find("session 999"), std::string::npos);
}

TEST(StoreFetch, VerifyDetectsAFlippedByteAndFileInfoDetectsASizeChange) {
    Fixture f;
    const std::string path = session_dir(f.tmp.store(), f.id) + "/panorama.png";
    std::string bad = f.png;
    bad[5000] = static_cast<char>(bad[5000] ^ 1);
    write_all(path, bad);
    auto v = f.store.verify(f.id);
    ASSERT_TRUE(v);
    ASSERT_EQ(v->mismatches.size(), 1U);  // angles.csv is intact
    const auto& m = v->mismatches[0];
    EXPECT_EQ(m.file, "panorama.png");
    EXPECT_FALSE(m.missing);
    EXPECT_EQ(m.expected_size_bytes, 10000U);
    EXPECT_EQ(m.actual_size_bytes, 10000U);
    EXPECT_EQ(m.expected_crc32, protocol::crc32(bytes_of(f.png)));
    EXPECT_EQ(m.actual_crc32, protocol::crc32(bytes_of(bad)));

    write_all(path, bad.substr(0, 9999));
    auto fi = f.store.file_info(f.id, "panorama.png");
    ASSERT_FALSE(fi);
    EXPECT_EQ(fi.error().code, StoreErrorCode::kCorrupt);
    EXPECT_EQ(to_result_code(fi.error().code), protocol::hid::ResultCode::kStorageError);
    fs::remove(path);
    v = f.store.verify(f.id);
    ASSERT_TRUE(v);
    ASSERT_EQ(v->mismatches.size(), 1U);
    EXPECT_TRUE(v->mismatches[0].missing);
    EXPECT_EQ(f.store.file_info(f.id, "panorama.png").error().code, StoreErrorCode::kCorrupt);
}

TEST(StoreFetch, RemoveDeletesTheSessionFromDiskAndList) {
    Fixture f;
    const SessionId other = commit_session(f.store, 10, 5);
    ASSERT_TRUE(f.store.remove(f.id));
    EXPECT_FALSE(fs::exists(session_dir(f.tmp.store(), f.id)));
    EXPECT_TRUE(fs::is_empty(f.tmp.store() + "/.trash"));
    EXPECT_EQ(f.store.file_info(f.id, "panorama.png").error().code, StoreErrorCode::kNotFound);
    EXPECT_EQ(f.store.remove(f.id).error().code, StoreErrorCode::kNotFound);
    const auto list = f.store.list();
    ASSERT_EQ(list.size(), 1U);
    EXPECT_EQ(list[0].id, other);
}

// A real full file system: a 256 KiB tmpfs (needs root / CAP_SYS_ADMIN).
TEST(StoreFetch, DiskFullIsReportedAndLeavesFilesWellFormed) {
    TempDir tmp;
    const std::string mnt = tmp.path() + "/small";
    fs::create_directories(mnt);
    if (::mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=256k") != 0)
        GTEST_SKIP() << "cannot mount a tmpfs here (needs CAP_SYS_ADMIN): " << std::strerror(errno);
    struct Unmount {
        std::string path;
        ~Unmount() { ::umount2(path.c_str(), MNT_DETACH); }
    } unmount{mnt};
    {
        auto store = open_or_die(mnt + "/sessions", open_limits());
        auto w = store.begin_session(SessionKind::kTrack, nlohmann::json::object());
        ASSERT_TRUE(w);
        const std::string big = pseudo_random(512 * 1024, 1);
        auto r = w->write_file("panorama.png", bytes_of(big));
        ASSERT_FALSE(r);
        EXPECT_EQ(r.error().code, StoreErrorCode::kNoSpace);
        EXPECT_NE(r.error().message().find("panorama.png"), std::string::npos) << r.error().message();
        EXPECT_FALSE(fs::exists(incoming_dir(mnt + "/sessions", w->id()) + "/panorama.png.tmp"));
        EXPECT_FALSE(fs::exists(incoming_dir(mnt + "/sessions", w->id()) + "/panorama.png"));
        // Append 1000-byte lines until the disk is full.
        const std::string line = std::string(999, 'x') + "\n";
        std::uint64_t appended = 0;
        StoreStatus st = Done{};
        for (int i = 0; i < 1000 && st; ++i) {
            st = w->append("tracks.csv", bytes_of(line));
            if (st) appended += line.size();
        }
        ASSERT_FALSE(st);
        EXPECT_EQ(st.error().code, StoreErrorCode::kNoSpace);
        EXPECT_GT(appended, 100'000U);  // most of the 256 KiB went to lines
        EXPECT_LT(appended, 256U * 1024U);
        const std::string on_disk = read_all(incoming_dir(mnt + "/sessions", w->id()) + "/tracks.csv");
        EXPECT_EQ(on_disk.size(), appended);  // cut back to the last whole line
        EXPECT_EQ(on_disk.back(), '\n');
        // The session can still be ended as incomplete, keeping the lines.
        auto info = w->abandon("storage full");
        ASSERT_TRUE(info) << info.error().message();
        EXPECT_EQ(info->find("tracks.csv")->size_bytes, appended);
        // A new session is refused up front when free space is short.
        StoreLimits limits = open_limits();
        limits.min_free_bytes = 64 * 1024;
        auto store2 = open_or_die(mnt + "/sessions", limits);
        auto w2 = store2.begin_session(SessionKind::kScan, nlohmann::json::object());
        ASSERT_FALSE(w2);
        EXPECT_EQ(w2.error().code, StoreErrorCode::kNoSpace);
    }
}

}  // namespace
}  // namespace emask::firmware::test
