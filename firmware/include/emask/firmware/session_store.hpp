// The crash-safe session store of emaskd (docs/firmware-store.md).
//
// A session is one directory of files (a scan: panorama.png,
// panorama_mask.png, angles.csv, metadata.json; a tracking session:
// tracks.csv, appended while it runs, and metadata.json) plus a manifest.json
// holding each file's size and CRC-32 (protocol/crc32.hpp, the CRC the host
// checks a fetch-blob against). Sessions are written in ROOT/.incoming/<id>/
// and renamed into ROOT/<id>/ only once every byte and the manifest are on
// disk. After a crash or power loss, open() turns whatever was left in
// .incoming into an *incomplete* session that keeps every captured byte, so a
// session is always either complete and verifiable or marked incomplete; it is
// never half-written silently.
//
// Threads: SessionStore's methods may be called from any thread (one internal
// mutex; the daemon's HID service lists and fetches while its storage thread
// writes). A SessionWriter is used by one thread at a time. None of this runs
// on the real-time frame path: the daemon hands frames to a storage thread.
//
// Files are created 0600 and directories 0700: face data is personal data.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "emask/firmware/store/store_error.hpp"
#include "emask/protocol/bytes.hpp"
#include "emask/protocol/hid/reply_payloads.hpp"

namespace emask::firmware {

// Session ids are the protocol's: u32, never 0 (docs/protocol.md §1.7.2).
// The store hands them out in increasing order and never reuses one, even
// after the session is deleted (ROOT/.next_id survives restarts).
using SessionId = std::uint32_t;
using protocol::hid::SessionKind;

struct StoreLimits {
    // Retention bounds, both enforced (0 = that bound is off). Bytes are the
    // sum of the sessions' data file sizes (manifest.json not counted).
    std::uint64_t max_bytes = 0;
    std::uint32_t max_sessions = 0;
    // begin_session() refuses (kNoSpace) when the file system holding ROOT
    // has fewer free bytes than this (statvfs f_bavail * f_frsize).
    std::uint64_t min_free_bytes = 16ULL * 1024 * 1024;
    // Durability cadence of append(): fsync once this many bytes are unsynced
    // or this long has passed since the last fsync of that file, whichever is
    // first (0 = fsync after every append). A kill -9 of the daemon loses
    // nothing (the bytes are in the page cache after write()); a power loss
    // loses at most this window.
    std::uint64_t append_sync_bytes = 64 * 1024;
    std::uint32_t append_sync_interval_ms = 1000;
};

struct StoredFile {
    std::string name;                   // blob name, e.g. "tracks.csv"
    std::uint64_t size_bytes = 0;       // < 2^32 (BlobChunk offsets are u32)
    std::uint32_t crc32 = 0;            // CRC-32 of the whole file
    bool appendable = false;            // written by append(): whole '\n'-terminated lines
    std::uint64_t truncated_bytes = 0;  // torn last-line bytes dropped by recovery
    bool partial = false;               // a write_file() interrupted by a crash (name ends ".tmp")
    friend bool operator==(const StoredFile&, const StoredFile&) = default;
};

struct SessionInfo {
    SessionId id = 0;
    SessionKind kind = SessionKind::kScan;
    bool complete = false;              // ended by commit(); false if abandoned or recovered
    std::uint64_t created_unix_us = 0;  // CLOCK_REALTIME at begin_session()
    std::uint64_t ended_unix_us = 0;    // CLOCK_REALTIME at commit/abandon/recovery
    std::string incomplete_reason;      // empty when complete
    nlohmann::json metadata = nlohmann::json::object();
    std::vector<StoredFile> files;  // sorted by name

    std::uint64_t total_bytes() const noexcept;
    // nullptr if the session has no file called `name`.
    const StoredFile* find(std::string_view name) const noexcept;
};

// The list-sessions entry of a session; total_bytes saturates at 2^32 - 1
// and file_count at 65535.
protocol::hid::SessionEntry to_session_entry(const SessionInfo& info) noexcept;

struct RemovedSession {
    SessionId id = 0;
    std::uint64_t bytes = 0;
    bool complete = false;
};

struct RetentionReport {
    std::vector<RemovedSession> removed;  // in removal order (oldest first)
    std::uint64_t bytes_after = 0;
    std::uint32_t sessions_after = 0;
    // Still above a bound after removing every candidate (only the newest
    // session, which retention never removes, is left).
    bool over_limit = false;
};

struct RecoveryAction {
    enum class What : std::uint8_t {
        kRecoveredIncomplete,  // an .incoming session became an incomplete session
        kRolledForward,        // commit had written a verified manifest: the rename was finished
        kRemovedEmpty,         // an .incoming directory with no data files was removed
        kFinishedDelete,       // a remove() interrupted by the crash was finished
        kRebuiltManifest,      // a stored session's manifest was unreadable: rebuilt as incomplete
    };
    What what = What::kRecoveredIncomplete;
    SessionId id = 0;
    std::string detail;  // e.g. "tracks.csv: dropped 17 torn bytes"
};

struct OpenReport {
    std::vector<RecoveryAction> recovery;
    RetentionReport retention;
};

struct ChunkRead {
    std::size_t length = 0;   // bytes written to the start of `out`
    std::uint32_t crc32 = 0;  // CRC-32 of those bytes
};

struct VerifyReport {
    struct Mismatch {
        std::string file;
        std::uint64_t expected_size_bytes = 0, actual_size_bytes = 0;
        std::uint32_t expected_crc32 = 0, actual_crc32 = 0;
        bool missing = false;
    };
    std::vector<Mismatch> mismatches;  // empty: every file matches the manifest
    bool ok() const noexcept { return mismatches.empty(); }
};

struct CommitReport {
    SessionInfo session;
    RetentionReport retention;
};

class SessionWriter;
namespace detail {
struct StoreState;  // firmware/src/store/store_state.hpp
struct WriterState;
}  // namespace detail

class SessionStore {
public:
    // Opens (creating it 0700 if needed) the store at `root_dir`, runs crash
    // recovery (every action is in recovery_report()) and retention.
    // Errors: kIo (root cannot be created or read; the path is named),
    // kCorrupt is never returned: unreadable manifests are rebuilt and reported.
    static StoreResult<SessionStore> open(const std::string& root_dir, const StoreLimits& limits);

    SessionStore(SessionStore&&) noexcept;
    SessionStore& operator=(SessionStore&&) noexcept;
    ~SessionStore();

    const OpenReport& recovery_report() const noexcept;
    const std::string& root_dir() const noexcept;

    // Starts a session in ROOT/.incoming/<id>/. `metadata` (a JSON object)
    // goes into the manifest. Runs retention first, then checks free space.
    // Errors: kBusy (a session is already being written), kInvalidArgument
    // (metadata not an object), kNoSpace (statvfs below min_free_bytes), kIo.
    StoreResult<SessionWriter> begin_session(SessionKind kind, nlohmann::json metadata);

    // Stored sessions (complete and incomplete), newest (highest id) first.
    // The session being written is not listed until it ends.
    std::vector<SessionInfo> list() const;
    // Errors: kNotFound (also for the session being written: it is not stored yet).
    StoreResult<SessionInfo> info(SessionId id) const;

    // Size and CRC-32 of one file, from the manifest (the FetchBlobReply
    // fields). Checks the on-disk size. Errors: kBadName (not a valid blob
    // name), kNotFound (no such session or file), kCorrupt (size on disk
    // differs from the manifest), kIo.
    StoreResult<StoredFile> file_info(SessionId id, std::string_view name) const;

    // Reads up to out.size() bytes of `name` from `offset` (any offset: a
    // fetch-blob resumes wherever the host asks). length 0 at the end of the
    // file. Errors: as file_info, plus kOutOfRange (offset > size).
    StoreResult<ChunkRead> read_chunk(SessionId id, std::string_view name, std::uint64_t offset,
                                      protocol::MutableByteSpan out) const;

    // Re-reads every file and compares size and CRC-32 with the manifest.
    // Errors: kNotFound, kIo. Mismatches are the report's content, not errors.
    StoreResult<VerifyReport> verify(SessionId id) const;

    // Deletes a stored session: renames it to ROOT/.trash/<id> (atomic, so a
    // crash mid-delete is finished by the next open()), then unlinks its
    // files and directory. Unlinking is not erasure on flash: see the docs.
    // Errors: kBusy (it is being written), kNotFound, kIo.
    StoreStatus remove(SessionId id);

    // Removes stored sessions until both limits hold: complete sessions
    // oldest first, then incomplete ones oldest first; never the session
    // being written and never the newest stored session. Errors: kIo.
    StoreResult<RetentionReport> enforce_retention();

    // Sessions and data bytes currently stored (the session being written excluded).
    std::uint32_t session_count() const;
    std::uint64_t stored_bytes() const;

private:
    explicit SessionStore(std::unique_ptr<detail::StoreState> state);
    std::unique_ptr<detail::StoreState> state_;
};

// One session being written. Destroying it without commit() or abandon()
// abandons it ("writer destroyed before commit"). The SessionStore must
// outlive it.
class SessionWriter {
public:
    SessionWriter(SessionWriter&&) noexcept;
    SessionWriter& operator=(SessionWriter&&) = delete;
    ~SessionWriter();

    SessionId id() const noexcept;
    SessionKind kind() const noexcept;

    // Writes a whole file atomically: NAME.tmp, fsync, rename to NAME, fsync
    // the directory. Errors: kBadName (invalid blob name, longer than 28
    // chars, ending ".tmp", "manifest.json", or already written), kOutOfRange
    // (>= 2^32 bytes), kNoSpace (the partial NAME.tmp is removed), kIo, kClosed.
    StoreStatus write_file(std::string_view name, protocol::ByteSpan bytes);

    // Appends whole lines (`bytes` must end in '\n') to a streaming file,
    // creating it on first use. The bytes reach the kernel before this
    // returns; fsync follows the StoreLimits cadence. Errors: kBadName (as
    // write_file, or a file written by write_file), kInvalidArgument (not
    // ending in '\n'), kOutOfRange, kNoSpace (the file is cut back to its last
    // whole line), kIo, kClosed.
    StoreStatus append(std::string_view name, protocol::ByteSpan bytes);

    // fsyncs every appendable file now. Errors: kIo, kClosed.
    StoreStatus sync();

    // Replaces the metadata written into the manifest at commit/abandon.
    // Errors: kInvalidArgument (not a JSON object), kClosed.
    StoreStatus set_metadata(nlohmann::json metadata);

    // Ends the session normally: fsyncs the files, writes manifest.json
    // (state "complete"), fsyncs it and the directory, renames the directory
    // into ROOT and fsyncs ROOT and .incoming, then runs retention (which
    // never removes this session). Errors: kIo, kNoSpace, kClosed. After an
    // error the session stays in .incoming; abandon() or the next open()
    // turns it into an incomplete session.
    StoreResult<CommitReport> commit();

    // Ends the session as incomplete (e.g. the scan was stopped by a fault),
    // keeping every file. Errors: as commit().
    StoreResult<SessionInfo> abandon(std::string_view reason);

    // Bytes written so far (all files) and fsyncs issued by append().
    std::uint64_t bytes_written() const noexcept;
    std::uint64_t append_sync_count() const noexcept;

private:
    friend class SessionStore;
    explicit SessionWriter(std::unique_ptr<detail::WriterState> state);
    std::unique_ptr<detail::WriterState> state_;
};

}  // namespace emask::firmware
