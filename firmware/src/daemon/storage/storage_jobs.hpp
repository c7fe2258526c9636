// The work items queued for the storage worker thread: session jobs (applied
// in posting order, interleaved with records) and host requests.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "daemon/storage/storage_worker.hpp"
#include "emask/protocol/hid/command.hpp"

namespace emask::firmware::daemon {

struct SessionJob {
    enum class Kind : std::uint8_t { kBegin, kWriteFile, kWritePng, kSetMetadata, kCommit, kAbandon };
    Kind kind = Kind::kBegin;
    // Records posted before this job: the worker applies exactly those first,
    // so a commit never overtakes a queued record.
    std::uint64_t records_before = 0;
    std::uint64_t generation = 0;  // begin: which posted session this is
    bool nested_begin = false;     // begin posted while a session was open
    SessionKind session_kind = SessionKind::kScan;
    nlohmann::json metadata;  // begin, set-metadata, commit/abandon final metadata
    std::string text;         // file name, or the abandon reason
    std::vector<std::uint8_t> bytes;
    PngBuffer image;
};

struct HostRequest {
    enum class Kind : std::uint8_t { kList, kFetch, kDelete };
    Kind kind = Kind::kList;
    std::uint16_t request_id = 0;
    std::uint16_t start_index = 0;     // list
    protocol::hid::FetchBlob fetch{};  // fetch
    SessionId session_id = 0;          // delete
};

}  // namespace emask::firmware::daemon
