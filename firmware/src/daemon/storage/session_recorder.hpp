// The worker thread's side of a session: applies records and session jobs to
// the SessionWriter, turns store results into StorageEvents and counters.
// Used by the worker thread only (open_session_id() excepted).
//
// Failure policy: an append or write that fails (kNoSpace, kIo, a bad name)
// is counted and logged, and the first one of a session posts kWriteFailed;
// the session stays open so commit/abandon keeps what was written. Every
// begun session ends with one kSessionCommitted or kSessionAbandoned.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "daemon/storage/event_outbox.hpp"
#include "daemon/storage/storage_counters.hpp"
#include "daemon/storage/storage_worker.hpp"
#include "emask/firmware/session_store.hpp"
#include "emask/protocol/bytes.hpp"

namespace emask::firmware::daemon {

class SessionRecorder {
public:
    SessionRecorder(SessionStore& store, StorageCounters& counters, EventOutbox& events);

    // -> kSessionBegun / kSessionBeginFailed. False if no session was begun.
    bool begin(SessionKind kind, nlohmann::json metadata);
    // A begin posted while a session was open: kSessionBeginFailed (kBusy),
    // the open session is untouched.
    void refuse_nested_begin();

    // Records and files of the open session. Without one (its begin failed)
    // records count as refused and files as write failures.
    void append(std::string_view name, protocol::ByteSpan text);
    void write_file(const std::string& name, protocol::ByteSpan bytes);
    void write_png(const std::string& name, const PngBuffer& image);
    void set_metadata(nlohmann::json metadata);

    // -> kSessionCommitted, or kWriteFailed followed by kSessionAbandoned.
    // `final_metadata`: an object replaces the metadata, null keeps it. An
    // object is also written as the session's metadata.json (unless one was
    // written already), with "files": {NAME: {"bytes", "crc32"}} for every
    // file written so far, so the file a host fetches carries the checksums
    // of the data files too (the manifest has them all, metadata.json's own
    // included).
    void commit(nlohmann::json final_metadata);
    // -> kSessionAbandoned. Nothing happens without an open session.
    void abandon(std::string_view reason, nlohmann::json final_metadata);

    bool has_session() const noexcept { return writer_.has_value(); }
    // Any thread: the id of the session being written, 0 if none.
    SessionId open_session_id() const noexcept { return open_id_.load(std::memory_order_acquire); }

private:
    void apply_final_metadata(nlohmann::json final_metadata);
    // Counts a failed append/write/metadata/commit, logs it, and posts
    // kWriteFailed if it is the session's first (or `always`).
    void write_failed(const StoreError& error, std::string_view what, bool always = false);
    void post(StorageEvent::Kind kind, protocol::hid::ResultCode code, std::string message);
    void close_session();

    SessionStore& store_;
    StorageCounters& counters_;
    EventOutbox& events_;
    std::optional<SessionWriter> writer_;
    std::atomic<SessionId> open_id_{0};
    SessionId session_id_ = 0;            // the open session (worker thread copy)
    bool failure_posted_ = false;         // kWriteFailed already posted for this session
    std::uint64_t session_failures_ = 0;  // failed writes in this session (logged at its end)
    struct FileSum {
        std::uint64_t bytes = 0;
        std::uint32_t crc32 = 0;
    };
    std::map<std::string, FileSum, std::less<>>
        sums_;  // per file of the open session (metadata.json's "files")
};

}  // namespace emask::firmware::daemon
