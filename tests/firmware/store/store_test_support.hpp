// Shared helpers of the session store tests: a temporary store root and
// small file utilities. Expected CRCs come from protocol crc32 (or, where
// noted, the published check value), never from the store under test.
#pragma once

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "emask/firmware/session_store.hpp"

namespace emask::firmware::test {

class TempDir {
public:
    TempDir() {
        std::string templ = (std::filesystem::temp_directory_path() / "emask-store-XXXXXX").string();
        if (::mkdtemp(templ.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
        path_ = templ;
    }
    ~TempDir() {
        std::error_code ec;
        std::filesystem::remove_all(path_, ec);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    const std::string& path() const { return path_; }
    std::string store() const { return path_ + "/sessions"; }

private:
    std::string path_;
};

inline protocol::ByteSpan bytes_of(const std::string& s) {
    return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

inline std::string read_all(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline void write_all(const std::string& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << text;
}

inline unsigned mode_of(const std::string& path) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) return 0xFFFF;
    return st.st_mode & 07777;
}

inline std::string session_dir(const std::string& root, SessionId id) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "%010u", static_cast<unsigned>(id));
    return root + "/" + buf;
}

inline std::string incoming_dir(const std::string& root, SessionId id) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "%010u", static_cast<unsigned>(id));
    return root + "/.incoming/" + buf;
}

// Deterministic pseudo-random bytes (xorshift), so failures reproduce.
inline std::string pseudo_random(std::size_t n, std::uint32_t seed) {
    std::string s(n, '\0');
    std::uint32_t x = seed | 1U;
    for (auto& c : s) {
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        c = static_cast<char>(x & 0xFF);
    }
    return s;
}

// Limits that never trigger retention and need no free space.
inline StoreLimits open_limits() {
    StoreLimits l;
    l.min_free_bytes = 0;
    return l;
}

// Opens the store or fails the test with the error message.
inline SessionStore open_or_die(const std::string& root, const StoreLimits& limits) {
    auto s = SessionStore::open(root, limits);
    if (!s) throw std::runtime_error("open failed: " + s.error().message());
    return std::move(*s);
}

// A committed session of `bytes` bytes in one file "data.bin".
inline SessionId commit_session(SessionStore& store, std::size_t bytes, std::uint32_t seed) {
    auto w = store.begin_session(SessionKind::kScan, nlohmann::json::object());
    if (!w) throw std::runtime_error("begin failed: " + w.error().message());
    const std::string data = pseudo_random(bytes, seed);
    if (!w->write_file("data.bin", bytes_of(data))) throw std::runtime_error("write_file failed");
    const SessionId id = w->id();
    if (!w->commit()) throw std::runtime_error("commit failed");
    return id;
}

}  // namespace emask::firmware::test
