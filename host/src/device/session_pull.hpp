// Pulling a whole session from the appliance into a directory, resumably:
// metadata.json first (its `files` table names every file with its size and
// CRC-32), then each file into NAME.partial, resumed from the bytes already
// there (fetch-blob at that offset, the whole file's CRC checked), renamed to
// NAME once verified against both the transfer and the table. A file that is
// already complete and matches the table is not fetched again.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "device/device_client.hpp"

namespace emask::host::device {

struct PulledFile {
    std::string name;
    std::uint64_t bytes = 0;
    std::uint32_t crc32 = 0;
    bool fetched = false;  // false: already complete on disk
    std::uint64_t resumed_from = 0;
};

struct PullResult {
    std::uint32_t session_id = 0;
    std::string dir;
    bool complete = false;          // the device's flag: the session ended normally
    std::string kind;               // "scan" or "track"
    std::string incomplete_reason;  // metadata.json's, when incomplete
    std::vector<PulledFile> files;
};

// Called as bytes arrive: file name, bytes of it so far, its size, and the
// whole session's bytes so far and total.
using PullProgress =
    std::function<void(const std::string& name, std::uint64_t file_done, std::uint64_t file_total,
                       std::uint64_t all_done, std::uint64_t all_total)>;

// Pulls session `session_id` into `dir` (created). Errors: kNotFound (no such
// session), kProtocol (metadata.json unreadable or without a files table, a
// CRC mismatch against the table), kIo naming the local path, and
// fetch_blob's. On error the .partial files stay for the next try.
drivers::Expected<PullResult> pull_session(
    DeviceClient& client, std::uint32_t session_id, const std::string& dir, const PullProgress& progress = {},
    std::chrono::milliseconds per_file_timeout = std::chrono::seconds(120));

}  // namespace emask::host::device
