#include "daemon/storage/host_replies.hpp"

#include <algorithm>
#include <cstddef>

#include "daemon/common/log.hpp"
#include "emask/protocol/hid/capacity.hpp"

namespace emask::firmware::daemon {

namespace hid = protocol::hid;

hid::Reply status_reply(std::uint16_t request_id, hid::Opcode opcode, hid::ResultCode result) noexcept {
    hid::Reply reply;
    reply.request_id = request_id;
    reply.opcode = opcode;
    reply.result = result;
    return reply;
}

std::vector<hid::Reply> session_list_replies(std::uint16_t request_id,
                                             std::span<const hid::SessionEntry> sessions,
                                             std::uint16_t start_index, hid::ReportSize size) {
    const std::size_t total = std::min<std::size_t>(sessions.size(), 0xFFFF);
    const std::size_t first = std::min<std::size_t>(start_index, total);
    const std::size_t per_part = hid::session_entries_per_reply(size);
    const std::size_t wanted = total - first;
    const std::size_t parts =
        std::clamp<std::size_t>((wanted + per_part - 1) / per_part, 1, hid::kMaxPartsPerFrame);

    std::vector<hid::Reply> replies;
    replies.reserve(parts);
    for (std::size_t part = 0; part < parts; ++part) {
        hid::SessionList list;
        list.start_index = static_cast<std::uint16_t>(std::min(first + part * per_part, total));
        list.total_sessions = static_cast<std::uint16_t>(total);
        const std::size_t count = std::min(per_part, total - list.start_index);
        list.count = static_cast<std::uint8_t>(count);
        std::copy_n(sessions.begin() + list.start_index, count, list.entries.begin());
        auto reply = hid::make_reply(request_id, hid::ResultCode::kOk, list, static_cast<std::uint8_t>(part),
                                     static_cast<std::uint8_t>(parts));
        if (!reply) {
            // Only a store bug (an entry with id 0) can fail the encoder.
            log_error("storage_list_encode_failed",
                      {{"part", static_cast<unsigned long>(part)}, {"error", reply.error().message()}});
            return {status_reply(request_id, hid::Opcode::kListSessions, hid::ResultCode::kInternalError)};
        }
        replies.push_back(*reply);
    }
    return replies;
}

bool send_reply_counted(HostReplySink& host, const hid::Reply& reply, std::chrono::milliseconds timeout,
                        StorageCounters& counters) {
    if (host.send_reply_wait(reply, timeout)) return true;
    counters.replies_failed.fetch_add(1, std::memory_order_relaxed);
    log_warning("storage_reply_dropped", {{"opcode", hid::to_string(reply.opcode)},
                                          {"request_id", static_cast<unsigned>(reply.request_id)},
                                          {"part", static_cast<unsigned>(reply.part_index)},
                                          {"timeout_ms", static_cast<long long>(timeout.count())}});
    return false;
}

}  // namespace emask::firmware::daemon
