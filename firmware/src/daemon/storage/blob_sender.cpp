#include "daemon/storage/blob_sender.hpp"

#include <algorithm>

#include "daemon/common/log.hpp"
#include "daemon/storage/host_replies.hpp"
#include "emask/protocol/hid/capacity.hpp"
#include "emask/protocol/hid/reply_payloads.hpp"

namespace emask::firmware::daemon {

namespace hid = protocol::hid;

BlobSender::BlobSender(const SessionStore& store, HostReplySink& host, StorageCounters& counters,
                       std::chrono::milliseconds timeout)
    : store_(store), host_(host), counters_(counters), timeout_(timeout) {}

void BlobSender::start(std::uint16_t request_id, const hid::FetchBlob& request) {
    if (active_) abort("replaced by a new fetch-blob");
    const std::string_view name = request.name.view();
    auto info = store_.file_info(request.session_id, name);
    if (!info) {
        log_info("storage_fetch_refused", {{"session", static_cast<unsigned long>(request.session_id)},
                                           {"file", name},
                                           {"error", info.error().message()}});
        send_reply_counted(
            host_, status_reply(request_id, hid::Opcode::kFetchBlob, to_result_code(info.error().code)),
            timeout_, counters_);
        return;
    }
    if (request.offset > info->size_bytes) {
        log_info("storage_fetch_refused", {{"session", static_cast<unsigned long>(request.session_id)},
                                           {"file", name},
                                           {"offset", static_cast<unsigned long>(request.offset)},
                                           {"size", static_cast<unsigned long long>(info->size_bytes)}});
        send_reply_counted(host_,
                           status_reply(request_id, hid::Opcode::kFetchBlob, hid::ResultCode::kBadArgument),
                           timeout_, counters_);
        return;
    }
    blob_id_ = static_cast<std::uint16_t>(blob_id_ + 1 == 0 ? 1 : blob_id_ + 1);
    const hid::FetchBlobReply payload{blob_id_, static_cast<std::uint32_t>(info->size_bytes), info->crc32};
    auto reply = hid::make_reply(request_id, hid::Opcode::kFetchBlob, hid::ResultCode::kOk, payload);
    if (!reply || !send_reply_counted(host_, *reply, timeout_, counters_)) return;  // the host asks again
    session_id_ = request.session_id;
    name_.assign(name);
    next_offset_ = request.offset;
    total_length_ = info->size_bytes;
    active_ = next_offset_ < total_length_;  // nothing to send from the end of the blob
}

void BlobSender::send_next_chunk() {
    if (!active_) return;
    const std::size_t capacity = hid::blob_data_capacity(host_.report_size());
    auto read = store_.read_chunk(session_id_, name_, next_offset_,
                                  protocol::MutableByteSpan(chunk_.data.data(), capacity));
    if (!read) return abort(read.error().message());
    if (read->length == 0)
        return abort("file shorter than its manifest");  // store checks sizes: not expected
    chunk_.blob_id = blob_id_;
    chunk_.offset = static_cast<std::uint32_t>(next_offset_);
    chunk_.length = static_cast<std::uint16_t>(read->length);
    if (!host_.send_blob_chunk(chunk_, timeout_)) return abort("host stopped reading");
    counters_.blob_chunks_sent.fetch_add(1, std::memory_order_relaxed);
    next_offset_ += read->length;
    if (next_offset_ >= total_length_) {
        active_ = false;
        log_debug("storage_fetch_done", {{"session", static_cast<unsigned long>(session_id_)},
                                         {"file", name_},
                                         {"blob_id", static_cast<unsigned>(blob_id_)}});
    }
}

void BlobSender::abort(std::string_view why) {
    if (!active_) return;
    active_ = false;
    counters_.blob_transfers_aborted.fetch_add(1, std::memory_order_relaxed);
    log_warning("storage_fetch_aborted", {{"session", static_cast<unsigned long>(session_id_)},
                                          {"file", name_},
                                          {"blob_id", static_cast<unsigned>(blob_id_)},
                                          {"offset", static_cast<unsigned long long>(next_offset_)},
                                          {"why", why}});
}

}  // namespace emask::firmware::daemon
