// The storage thread of emaskd (docs/firmware-storage-worker.md): the one
// thread that writes sessions to the SessionStore and answers the host's
// list-sessions, fetch-blob and delete-session requests, so that no disk I/O
// ever runs on the real-time frame path or in the control loop.
//
// Producers never wait: every posting call copies or moves its arguments into
// a fixed-capacity queue and returns false (counted) when there is no room.
// Records (append_record) and session jobs (begin/write/metadata/commit/
// abandon) are applied in the order they were posted, whichever thread posted
// them; host requests are served between them, one blob chunk or list part
// at a time, so a long fetch never stalls a recording.
//
// Results the control loop must act on come back as StorageEvents
// (event_fd() + pop_event()). Every begun session ends with exactly one
// kSessionCommitted or kSessionAbandoned event; kWriteFailed is posted at most
// once per session for append/write failures, and once more if commit fails
// (the worker then abandons the session, keeping what was written).
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "daemon/common/sinks.hpp"
#include "emask/drivers/png.hpp"
#include "emask/firmware/session_store.hpp"
#include "emask/protocol/hid/command.hpp"
#include "emask/protocol/hid/reply.hpp"

namespace emask::firmware::daemon {

// An image the worker encodes to PNG on its own thread (write_png). Rows are
// stride_bytes apart; pixels must hold stride_bytes * (height_px - 1) + one row.
struct PngBuffer {
    std::vector<std::uint8_t> pixels;
    std::uint32_t width_px = 0, height_px = 0, stride_bytes = 0;
    drivers::PngPixel pixel = drivers::PngPixel::kGray8;
};

struct StorageEvent {
    enum class Kind : std::uint8_t {
        kSessionBegun,        // session_id is the new session's
        kSessionBeginFailed,  // code/message: why (e.g. kStorageError "... no-space ...")
        kSessionCommitted,    // message: "N files, M bytes" summary
        kSessionAbandoned,    // code kOk: stored as incomplete; otherwise the abandon itself failed
                              // and the next open() recovers the session as incomplete
        kWriteFailed,         // an append/write failed (first one of the session) or commit failed
    };
    Kind kind = Kind::kSessionBegun;
    SessionId session_id = 0;
    protocol::hid::ResultCode code = protocol::hid::ResultCode::kOk;  // failures: to_result_code(store error)
    std::string message;  // failures: StoreError::message(); commit: summary
};

struct StorageWorkerOptions {
    std::size_t record_slots = 256;                // queued append_record() texts
    std::size_t record_slot_bytes = 32 * 1024;     // longest single append_record() text
    std::size_t job_queue = 32;                    // begin/write/commit/abandon/metadata jobs
    std::size_t host_queue = 16;                   // list/fetch/delete requests
    std::chrono::milliseconds reply_timeout{500};  // waiting for room in the HID queues
    std::size_t event_queue = 64;                  // StorageEvents not yet popped (overflow counted)
};

struct StorageStats {
    std::uint64_t records_appended = 0, records_refused = 0 /* full, too long, no session */,
                  record_bytes = 0;
    std::uint64_t jobs_refused = 0 /* full, no session */, files_written = 0,
                  write_failures = 0 /* appends, writes, metadata, commits that failed */;
    std::uint64_t host_requests = 0, host_requests_refused = 0 /* host queue full */, blob_chunks_sent = 0,
                  blob_transfers_aborted = 0 /* replaced by a new fetch, host too slow, read error */;
    std::uint64_t replies_failed = 0;  // a Reply (or list part) the HID queue had no room for in time
    std::uint64_t events_dropped = 0;  // the event queue was full
    std::string last_error;            // the latest failure, one line
};

class StorageWorker final : public RecordSink {
public:
    // Starts the worker thread. `store` and `host` must outlive the worker.
    // Allocates every queue slot here (record_slots * record_slot_bytes bytes
    // of record buffers); zero sizes are raised to 1.
    static std::unique_ptr<StorageWorker> start(SessionStore& store, HostReplySink& host,
                                                StorageWorkerOptions options = {});
    ~StorageWorker();  // drains queued work, abandons a still-open session ("daemon stopping"), joins

    StorageWorker(const StorageWorker&) = delete;
    StorageWorker& operator=(const StorageWorker&) = delete;

    // Control thread, never waiting (false: queue full or no session open, counted in jobs_refused):
    // -> kSessionBegun{id} / kSessionBeginFailed. A begin while a session is
    // open is queued and fails with kBusy without disturbing the open one.
    bool begin_session(SessionKind kind, nlohmann::json metadata);
    // RecordSink, allocation-free: `text` (whole '\n'-terminated lines, at most
    // record_slot_bytes()) is copied into a pre-reserved slot. False (counted
    // in records_refused): queue full, too long, empty or not ending in '\n',
    // name longer than 32 chars, no session open (or its begin failed).
    bool append_record(std::string_view name, std::string_view text) override;
    std::size_t record_slot_bytes() const noexcept override;
    bool write_file(std::string name, std::vector<std::uint8_t> bytes);  // moved in; failure -> kWriteFailed
    bool write_png(std::string name, PngBuffer image);                   // encoded on the worker thread
    bool set_metadata(nlohmann::json metadata);  // replaces the session's metadata (a JSON object)
    // -> kSessionCommitted / kWriteFailed (+ kSessionAbandoned). `final_metadata`:
    // an object replaces the metadata; null keeps what was set.
    bool commit(nlohmann::json final_metadata);
    bool abandon(std::string reason,
                 nlohmann::json final_metadata);  // -> kSessionAbandoned (incomplete, everything kept)

    // Host requests already admitted by the control thread; the worker sends
    // the Reply (and BlobChunks) itself. False: host queue full (counted in
    // host_requests_refused): the caller answers kBusy.
    bool list_sessions(std::uint16_t request_id, std::uint16_t start_index);
    bool fetch_blob(std::uint16_t request_id, const protocol::hid::FetchBlob& request);
    bool delete_session(std::uint16_t request_id, SessionId id);

    int event_fd() const noexcept;  // readable while events are queued
    bool pop_event(StorageEvent& out);
    StorageStats stats() const;
    std::optional<SessionId> open_session() const;  // the session being written, if any

    // Waits until everything posted so far has been applied and no host
    // answer is in progress (tests, orderly shutdown). False on timeout.
    bool wait_idle(std::chrono::milliseconds timeout) const;

private:
    struct Impl;  // storage_worker.cpp
    explicit StorageWorker(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace emask::firmware::daemon
