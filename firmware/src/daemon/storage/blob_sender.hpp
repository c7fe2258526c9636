// One fetch-blob transfer at a time (docs/protocol.md §1.9): the
// FetchBlobReply with the whole blob's length and CRC-32, then BlobChunk
// reports from the requested offset to the end, one per send_next_chunk()
// so the worker can apply records between chunks. Worker thread only.
//
// A transfer ends early (counted in blob_transfers_aborted, logged) when a
// new fetch-blob replaces it, the host stops reading (a chunk is not taken
// within the timeout), or the file can no longer be read (e.g. deleted).
// The host resumes with fetch-blob(offset = bytes received).
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>

#include "daemon/common/sinks.hpp"
#include "daemon/storage/storage_counters.hpp"
#include "emask/firmware/session_store.hpp"
#include "emask/protocol/hid/blob_chunk.hpp"
#include "emask/protocol/hid/command.hpp"

namespace emask::firmware::daemon {

class BlobSender {
public:
    BlobSender(const SessionStore& store, HostReplySink& host, StorageCounters& counters,
               std::chrono::milliseconds timeout);

    // Answers fetch-blob `request`: a running transfer is aborted first. Sends
    // the FetchBlobReply (ok) or a Reply with the store error's result code
    // (not-found for an unknown session or file and for the session being
    // written; bad-argument for an offset beyond the end).
    void start(std::uint16_t request_id, const protocol::hid::FetchBlob& request);
    bool active() const noexcept { return active_; }
    SessionId session() const noexcept { return session_id_; }
    // Reads and sends the next chunk; the transfer ends after the last byte.
    void send_next_chunk();
    void abort(std::string_view why);

private:
    const SessionStore& store_;
    HostReplySink& host_;
    StorageCounters& counters_;
    std::chrono::milliseconds timeout_;
    bool active_ = false;
    SessionId session_id_ = 0;
    std::string name_;
    std::uint16_t blob_id_ = 0;  // of the running (or last) transfer; never 0 once one started
    std::uint64_t next_offset_ = 0;
    std::uint64_t total_length_ = 0;
    protocol::hid::BlobChunk chunk_{};  // reused: 1 KiB, not on the stack per call
};

}  // namespace emask::firmware::daemon
