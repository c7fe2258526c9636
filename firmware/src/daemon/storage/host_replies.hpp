// The Replies the storage worker answers host requests with (docs/protocol.md
// §1.6-1.7): payload-less results, and the parts of a list-sessions answer.
// Pure functions, so the paging arithmetic is tested without a thread.
#pragma once

#include <chrono>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "daemon/common/sinks.hpp"
#include "daemon/storage/storage_counters.hpp"
#include "emask/protocol/hid/reply.hpp"
#include "emask/protocol/hid/reply_payloads.hpp"

namespace emask::firmware::daemon {

// A Reply with no payload: the opcode echoed and `result` set.
protocol::hid::Reply status_reply(std::uint16_t request_id, protocol::hid::Opcode opcode,
                                  protocol::hid::ResultCode result) noexcept;

// The parts of a list-sessions answer for `sessions` (newest first) from
// `start_index`: session_entries_per_reply(size) entries per part, at most
// 255 parts (the host asks again from start_index + count for the rest).
// No session from start_index on (also start_index beyond the end): one part
// with count 0 and start_index = min(start_index, total). More than 65535
// sessions are listed as the first 65535 (total_sessions is a u16).
std::vector<protocol::hid::Reply> session_list_replies(std::uint16_t request_id,
                                                       std::span<const protocol::hid::SessionEntry> sessions,
                                                       std::uint16_t start_index,
                                                       protocol::hid::ReportSize size);

// Sends `reply`, waiting up to `timeout` for room. A failure is counted
// (replies_failed) and logged with the opcode and request id.
bool send_reply_counted(HostReplySink& host, const protocol::hid::Reply& reply,
                        std::chrono::milliseconds timeout, StorageCounters& counters);

}  // namespace emask::firmware::daemon
