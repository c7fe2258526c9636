// Internal state shared by SessionStore and SessionWriter.
#pragma once

#include <chrono>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "emask/firmware/session_store.hpp"
#include "manifest.hpp"
#include "posix_io.hpp"

namespace emask::firmware::detail {

inline constexpr const char* kIncomingDir = ".incoming";
inline constexpr const char* kTrashDir = ".trash";
inline constexpr const char* kNextIdName = ".next_id";
inline constexpr const char* kNextIdTmp = ".next_id.tmp";
inline constexpr const char* kPartialSuffix = ".tmp";
// Space set aside in each .incoming session at begin_session() and released
// just before its manifest is written, so that a session can still be ended
// (commit, abandon, recovery) when the disk filled up while it was recorded.
inline constexpr const char* kReserveName = ".reserve";
inline constexpr std::uint64_t kReserveBytes = 64 * 1024;
// Writer names leave room for ".tmp" within the protocol's 32 chars, so a
// write_file interrupted by a crash is still fetchable as NAME.tmp.
inline constexpr std::size_t kMaxWriterNameChars = 28;
inline constexpr std::uint64_t kMaxFileBytes = 0xFFFFFFFFULL;  // BlobChunk offsets are u32

struct StoreState {
    std::mutex mu;  // guards everything below except the const paths and limits
    std::string root, incoming, trash;
    StoreLimits limits;
    std::map<SessionId, SessionInfo> index;  // stored sessions (not the active one)
    SessionId active = 0;                    // session being written, 0 = none
    SessionId next_id = 1;
    OpenReport report;
};

struct WriterFile {
    std::string name;
    bool appendable = false;
    Fd fd;  // open while appending; closed for write_file files
    std::uint64_t size_bytes = 0;
    std::uint32_t crc32 = 0;
    std::uint64_t unsynced_bytes = 0;
    std::chrono::steady_clock::time_point last_sync{};
};

struct WriterState {
    StoreState* store = nullptr;
    SessionHeader header;
    std::string dir;  // ROOT/.incoming/<id>
    std::vector<WriterFile> files;
    bool closed = false;
    std::uint64_t bytes_written = 0;
    std::uint64_t sync_count = 0;
};

// True for names a data file of a session may have on disk: valid blob names
// other than manifest.json (names starting with '.' are the store's own).
bool is_data_file_name(const std::string& name) noexcept;

// Writes manifest.json for `info` into `dir` (an .incoming/<id> directory),
// removes the store's own dot-files there, and renames `dir` to ROOT/<id>
// with the fsyncs of docs/firmware-store.md. Disk only: no lock needed.
StoreStatus finalize_session(const StoreState& store, const std::string& dir, const SessionInfo& info);

// Retention with store.mu held. Never removes `keep` (0 = none) nor the newest.
StoreResult<RetentionReport> enforce_retention_locked(StoreState& store);

}  // namespace emask::firmware::detail
