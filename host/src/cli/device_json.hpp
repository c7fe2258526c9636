// The machine-readable (--json) and human-readable forms of what the device
// commands print: appliances, Status + get-info, sessions, pulled sessions.
// The JSON field names are the CLI specification's (docs/host-cli.md).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "device/discovery.hpp"
#include "device/session_pull.hpp"
#include "emask/protocol/hid/reply_payloads.hpp"
#include "emask/protocol/hid/status.hpp"

namespace emask::host::cli {

// {"url","transport","serial","product","path"}
nlohmann::json device_entry_json(const device::DeviceEntry& entry);

// {"state","progress_permille","fault_bits","faults":[names],"session_id",
//  "frame_count","dropped_frame_count","undelivered_report_count",
//  "timestamp_us"} and, with `info`, "firmware_version","board",
//  "report_size","protocol_version" (null without it).
nlohmann::json status_json(const protocol::hid::Status& status,
                           const std::optional<protocol::hid::InfoReply>& info);

// {"session_id","kind","complete","created_unix_us","created","total_bytes","file_count"}
nlohmann::json session_json(const protocol::hid::SessionEntry& session);

// {"session_id","dir","complete","kind","incomplete_reason","files":[{"name",
//  "bytes","crc32","fetched","resumed_from"}]}
nlohmann::json pull_result_json(const device::PullResult& result);

// Each set fault bit's name ("estop", ...); "bitN" for a reserved one.
std::vector<std::string> fault_list(std::uint32_t fault_bits);

// "scan" / "track".
const char* kind_name(protocol::hid::SessionKind kind) noexcept;

// µs since 1970 UTC → "2026-12-14T06:30:12Z".
std::string iso8601_utc(std::uint64_t unix_us);

// A session's folder name under `sessions pull --all`: 10 digits, zero-padded.
std::string session_dir_name(std::uint32_t session_id);

// One human line of a Status: "idle progress=0‰ faults=none session=0
// frames=0 dropped=0 undelivered=0".
std::string status_line(const protocol::hid::Status& status);

}  // namespace emask::host::cli
