// The storage worker's counters, shared by its parts: the posting side (any
// thread, lock-free increments) and the worker thread. stats() snapshots them.
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>

#include "daemon/storage/storage_worker.hpp"

namespace emask::firmware::daemon {

class StorageCounters {
public:
    std::atomic<std::uint64_t> records_appended{0};
    std::atomic<std::uint64_t> records_refused{0};
    std::atomic<std::uint64_t> record_bytes{0};
    std::atomic<std::uint64_t> jobs_refused{0};
    std::atomic<std::uint64_t> files_written{0};
    std::atomic<std::uint64_t> write_failures{0};
    std::atomic<std::uint64_t> host_requests{0};
    std::atomic<std::uint64_t> host_requests_refused{0};
    std::atomic<std::uint64_t> blob_chunks_sent{0};
    std::atomic<std::uint64_t> blob_transfers_aborted{0};
    std::atomic<std::uint64_t> replies_failed{0};
    std::atomic<std::uint64_t> events_dropped{0};

    // Worker thread only (allocates).
    void set_last_error(std::string message) {
        std::lock_guard<std::mutex> lock(error_mutex_);
        last_error_ = std::move(message);
    }

    StorageStats snapshot() const {
        StorageStats s;
        s.records_appended = records_appended.load(std::memory_order_relaxed);
        s.records_refused = records_refused.load(std::memory_order_relaxed);
        s.record_bytes = record_bytes.load(std::memory_order_relaxed);
        s.jobs_refused = jobs_refused.load(std::memory_order_relaxed);
        s.files_written = files_written.load(std::memory_order_relaxed);
        s.write_failures = write_failures.load(std::memory_order_relaxed);
        s.host_requests = host_requests.load(std::memory_order_relaxed);
        s.host_requests_refused = host_requests_refused.load(std::memory_order_relaxed);
        s.blob_chunks_sent = blob_chunks_sent.load(std::memory_order_relaxed);
        s.blob_transfers_aborted = blob_transfers_aborted.load(std::memory_order_relaxed);
        s.replies_failed = replies_failed.load(std::memory_order_relaxed);
        s.events_dropped = events_dropped.load(std::memory_order_relaxed);
        std::lock_guard<std::mutex> lock(error_mutex_);
        s.last_error = last_error_;
        return s;
    }

private:
    mutable std::mutex error_mutex_;
    std::string last_error_;
};

}  // namespace emask::firmware::daemon
