#include "device/device_client.hpp"

#include <algorithm>
#include <array>
#include <sstream>
#include <thread>
#include <utility>
#include <variant>

#include "device/frame_seq.hpp"
#include "device/reply_check.hpp"
#include "emask/protocol/crc32.hpp"
#include "emask/protocol/hid/blob_chunk.hpp"
#include "emask/protocol/hid/input_report.hpp"

namespace emask::host::device {
namespace {

namespace ph = protocol::hid;
using drivers::monotonic_now_us;

// Enough for any frame the daemon may send (the tracker's capacity is far below).
constexpr std::size_t kSpotStorage = 4096;
// Chunks that stop arriving for this long mean the transfer was lost.
constexpr MonotonicUs kBlobStallUs = 1'000'000;
// Stray replies kept for inspection (all are counted).
constexpr std::size_t kStrayRepliesKept = 64;
// Request ids of retried commands already answered: a second answer to one
// of them is the device answering both tries, not a stray.
constexpr std::size_t kAnsweredRetriesKept = 16;

MonotonicUs deadline_after(std::chrono::milliseconds timeout) {
    return monotonic_now_us() + static_cast<MonotonicUs>(std::max<std::int64_t>(timeout.count(), 0)) * 1000;
}

std::int32_t ms_left(MonotonicUs deadline_us, std::int32_t cap_ms) {
    const MonotonicUs now = monotonic_now_us();
    if (now >= deadline_us) return 0;
    return static_cast<std::int32_t>(std::min<MonotonicUs>((deadline_us - now) / 1000 + 1, cap_ms));
}

// One fetch-blob in progress. At namespace scope: clang refuses
// std::optional::emplace of a nested struct with default member initialisers.
struct BlobTransfer {
    ph::BlobReceiver receiver;
    std::uint32_t offset = 0;        // first byte held in `data` (the caller's prefix length)
    std::vector<std::uint8_t> data;  // bytes [offset, total)
    bool complete = false;
    bool gap = false;
    bool failed = false;
    std::string failure;
    MonotonicUs last_chunk_us = 0;
    const BlobProgress* progress = nullptr;
    const BlobSink* sink = nullptr;
};

// What one read brought.
struct ReadOutcome {
    bool got_report = false;
    std::optional<ph::Reply> reply;  // the Reply awaited, when it came
    bool status = false;             // a Status report (last_status holds it)
};

bool is_idempotent(ph::Opcode opcode) {
    switch (opcode) {
        case ph::Opcode::kGetInfo:
        case ph::Opcode::kGetStatus:
        case ph::Opcode::kListSessions:
        case ph::Opcode::kFetchBlob:
        case ph::Opcode::kStop:
        case ph::Opcode::kClearFault:
        case ph::Opcode::kDeleteSession:
        case ph::Opcode::kSetLight:
        case ph::Opcode::kSetSpots: return true;
        case ph::Opcode::kStartScan:
        case ph::Opcode::kStartTracking: return false;
    }
    return false;
}

// Feeds bytes the caller already holds through the receiver, so that its
// running CRC covers the whole blob.
void feed_prefix(ph::BlobReceiver& receiver, std::uint16_t blob_id, std::span<const std::uint8_t> prefix) {
    ph::BlobChunk chunk;
    chunk.blob_id = blob_id;
    for (std::size_t at = 0; at < prefix.size(); at += ph::kMaxBlobChunkBytes) {
        chunk.offset = static_cast<std::uint32_t>(at);
        chunk.length = static_cast<std::uint16_t>(std::min(ph::kMaxBlobChunkBytes, prefix.size() - at));
        std::copy_n(prefix.begin() + static_cast<std::ptrdiff_t>(at), chunk.length, chunk.data.begin());
        (void)receiver.accept(chunk);
    }
}

}  // namespace

struct DeviceClient::Impl {
    explicit Impl(std::unique_ptr<drivers::HidEndpoint> ep)
        : endpoint(std::move(ep)),
          rx(2048),
          spot_storage(kSpotStorage),
          assembler(std::span<ph::SpotRecord>(spot_storage)) {}

    std::string url;
    std::unique_ptr<drivers::HidEndpoint> endpoint;
    std::vector<std::uint8_t> rx;
    std::vector<ph::SpotRecord> spot_storage;
    ph::FrameAssembler assembler;
    FrameSeqTracker seq;
    std::vector<AssembledFrame> frames;
    std::optional<ph::Status> last_status;
    std::vector<ReceivedStatus> statuses;
    bool keep_history = true;
    std::vector<ph::Reply> stray_replies;
    std::array<std::uint16_t, kAnsweredRetriesKept> answered_retries{};
    std::size_t answered_retries_next = 0;
    std::optional<BlobTransfer> blob;
    // The blob_id whose chunks are wanted; none while a (re)quest's reply is
    // awaited, so that chunks of an abandoned transfer are ignored.
    std::optional<std::uint16_t> blob_id;
    std::uint16_t request_id = 0;
    DeviceClientCounters counters;
    StatusHandler status_handler;
    FrameHandler frame_handler;

    std::uint16_t next_request_id() noexcept { return ++request_id == 0 ? ++request_id : request_id; }

    void remember_answered_retry(std::uint16_t id) {
        answered_retries[answered_retries_next] = id;
        answered_retries_next = (answered_retries_next + 1) % answered_retries.size();
    }
    bool is_answered_retry(std::uint16_t id) const {
        return id != 0 &&
               std::find(answered_retries.begin(), answered_retries.end(), id) != answered_retries.end();
    }

    Status send_report(std::span<const std::uint8_t> report, MonotonicUs deadline_us);
    ReadOutcome read_one(std::int32_t wait_ms, std::optional<std::uint16_t> want);
    void sort_frame_part(const ph::CentroidFrame& part, MonotonicUs now);
    void sort_blob_chunk(const ph::BlobChunk& chunk, MonotonicUs now);
    void sort_status(const ph::Status& status, MonotonicUs now);
    Expected<ph::Reply> wait_reply(std::uint16_t request_id, MonotonicUs deadline_us);
    Expected<ph::Reply> command(const ph::CommandArgs& args, const CommandPolicy& policy);
    Expected<ph::Reply> fetch_request(std::uint32_t session, const std::string& name, std::uint32_t offset,
                                      MonotonicUs deadline_us);
};

// ---- connecting ----

Expected<DeviceClient> DeviceClient::connect(const std::string& url, std::chrono::milliseconds timeout) {
    const MonotonicUs deadline = deadline_after(timeout);
    for (;;) {
        auto opened = drivers::open_hid_host_endpoint(url, "--device");
        if (opened) {
            auto impl = std::make_unique<Impl>(std::move(*opened));
            impl->url = url;
            return DeviceClient(std::move(impl));
        }
        // kNotFound: not plugged in yet, or the daemon's device end is not on
        // the virtual link yet. Everything else will not change by waiting.
        if (opened.status().code() != StatusCode::kNotFound || monotonic_now_us() >= deadline) {
            std::string message = opened.status().message();
            if (message.find(url) == std::string::npos) message = url + ": " + message;
            if (opened.status().code() == StatusCode::kNotFound)
                message += " (waited " + std::to_string(timeout.count()) + " ms)";
            return Status(opened.status().code(), message);
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
}

DeviceClient DeviceClient::adopt(std::unique_ptr<drivers::HidEndpoint> endpoint) {
    auto impl = std::make_unique<Impl>(std::move(endpoint));
    impl->url = impl->endpoint->url();
    return DeviceClient(std::move(impl));
}

DeviceClient::DeviceClient(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
DeviceClient::DeviceClient(DeviceClient&&) noexcept = default;
DeviceClient& DeviceClient::operator=(DeviceClient&&) noexcept = default;
DeviceClient::~DeviceClient() = default;

const std::string& DeviceClient::url() const noexcept { return impl_->url; }

// ---- sorting what arrives ----

Status DeviceClient::Impl::send_report(std::span<const std::uint8_t> report, MonotonicUs deadline_us) {
    Status last(StatusCode::kTimeout, "not sent");
    for (;;) {
        last = endpoint->send(report, 5);
        if (last) {
            ++counters.commands_sent;
            return last;
        }
        if (last.code() == StatusCode::kInvalidArgument) return last;
        if (last.code() != StatusCode::kTimeout) ++counters.link_errors;
        if (monotonic_now_us() >= deadline_us) return last;
        // Keep reading while the OUT slot is busy or the link is down.
        (void)read_one(2, std::nullopt);
    }
}

void DeviceClient::Impl::sort_status(const ph::Status& status, MonotonicUs now) {
    ++counters.statuses;
    last_status = status;
    const ReceivedStatus received{status, now};
    if (keep_history) statuses.push_back(received);
    if (status_handler) status_handler(received);
}

void DeviceClient::Impl::sort_frame_part(const ph::CentroidFrame& part, MonotonicUs now) {
    ++counters.frame_parts;
    const auto outcome = assembler.accept(part);
    // A frame that lost a part, or did not fit, is never presented.
    counters.frames_incomplete = assembler.frames_incomplete() + assembler.frames_overflowed();
    counters.parts_orphaned = assembler.parts_orphaned();
    if (outcome != ph::FrameAssembler::Outcome::kFrameComplete) return;
    ++counters.frames;
    const std::uint32_t skipped = seq.complete(assembler.header().frame_seq);
    if (skipped > 0) {
        ++counters.frame_seq_gaps;
        counters.frames_skipped += skipped;
    }
    if (frame_handler) {
        const FrameView view{assembler.header(), assembler.spots(), now, skipped};
        frame_handler(view);
        return;
    }
    const auto spots = assembler.spots();
    frames.push_back({assembler.header(), {spots.begin(), spots.end()}, now});
}

void DeviceClient::Impl::sort_blob_chunk(const ph::BlobChunk& chunk, MonotonicUs now) {
    ++counters.blob_chunks;
    if (!blob || blob->complete || blob->failed || !blob_id || chunk.blob_id != *blob_id) {
        ++counters.blob_chunks_ignored;
        return;
    }
    blob->last_chunk_us = now;
    const auto outcome = blob->receiver.accept(chunk);
    using O = ph::BlobReceiver::Outcome;
    if (outcome == O::kAppended || outcome == O::kComplete || outcome == O::kCrcMismatch) {
        if (chunk.offset < blob->offset) {
            // Cannot happen (the receiver starts at the prefix), but never
            // write before the buffer.
            blob->failed = true;
            blob->failure = "chunk at offset " + std::to_string(chunk.offset) + " before the resume offset";
            return;
        }
        std::copy(chunk.data.begin(), chunk.data.begin() + chunk.length,
                  blob->data.begin() + (chunk.offset - blob->offset));
        if (blob->sink && *blob->sink) (*blob->sink)(chunk.offset, chunk.data_bytes());
        if (blob->progress && *blob->progress)
            (*blob->progress)(blob->receiver.resume_offset(), blob->receiver.total_length());
    }
    if (outcome == O::kComplete) blob->complete = true;
    if (outcome == O::kCrcMismatch) {
        blob->failed = true;
        blob->failure = "CRC-32 of the whole blob does not match the FetchBlobReply";
    }
    if (outcome == O::kOverrun) {
        blob->failed = true;
        blob->failure = "chunk at offset " + std::to_string(chunk.offset) + " runs past the blob's end";
    }
    if (outcome == O::kGap) blob->gap = true;
    if (outcome == O::kNotOurs) ++counters.blob_chunks_ignored;
}

ReadOutcome DeviceClient::Impl::read_one(std::int32_t wait_ms, std::optional<std::uint16_t> want) {
    ReadOutcome out;
    auto got = endpoint->receive(rx, wait_ms);
    if (!got) {
        if (got.status().code() != StatusCode::kTimeout) {
            // Unplugged or the daemon is gone: the endpoint reopens by itself
            // on later calls; do not spin meanwhile.
            ++counters.link_errors;
            std::this_thread::sleep_for(std::chrono::milliseconds(std::clamp(wait_ms, 1, 20)));
        }
        return out;
    }
    out.got_report = true;
    ++counters.reports;
    const MonotonicUs now = monotonic_now_us();
    auto decoded = ph::decode_input_report(std::span<const std::uint8_t>(rx.data(), *got));
    if (!decoded) {
        ++counters.undecodable;
        return out;
    }
    if (auto* status = std::get_if<ph::Status>(&*decoded)) {
        sort_status(*status, now);
        out.status = true;
        return out;
    }
    if (auto* part = std::get_if<ph::CentroidFrame>(&*decoded)) {
        sort_frame_part(*part, now);
        return out;
    }
    if (auto* chunk = std::get_if<ph::BlobChunk>(&*decoded)) {
        sort_blob_chunk(*chunk, now);
        return out;
    }
    const ph::Reply& reply = std::get<ph::Reply>(*decoded);
    ++counters.replies;
    if (want && reply.request_id == *want) {
        out.reply = reply;
        return out;
    }
    if (is_answered_retry(reply.request_id)) return out;  // the answer to an earlier try
    ++counters.stray_replies;
    if (stray_replies.size() < kStrayRepliesKept) stray_replies.push_back(reply);
    return out;
}

// ---- commands ----

Expected<ph::Reply> DeviceClient::Impl::wait_reply(std::uint16_t id, MonotonicUs deadline_us) {
    for (;;) {
        if (auto r = read_one(ms_left(deadline_us, 20), id); r.reply) return *r.reply;
        if (monotonic_now_us() >= deadline_us) return Status(StatusCode::kTimeout, "no reply");
    }
}

Expected<ph::Reply> DeviceClient::Impl::command(const ph::CommandArgs& args, const CommandPolicy& policy) {
    const ph::Opcode opcode = ph::opcode_of(args);
    const ph::Command cmd{next_request_id(), args};
    std::vector<std::uint8_t> report(endpoint->report_bytes());
    if (auto encoded = ph::encode(cmd, report); !encoded)
        return Status(StatusCode::kInvalidArgument, opcode_text(opcode) + ": " + encoded.error().message());
    const int tries = is_idempotent(opcode) ? 1 + std::max(policy.retries, 0) : 1;
    Status last_send;
    for (int attempt = 0; attempt < tries; ++attempt) {
        if (attempt > 0) ++counters.command_retries;
        const MonotonicUs deadline = deadline_after(policy.timeout);
        last_send = send_report(report, deadline);
        if (!last_send) {
            if (last_send.code() == StatusCode::kInvalidArgument)
                return Status(last_send.code(),
                              "sending " + opcode_text(opcode) + ": " + last_send.message());
            continue;  // the link stayed down (or the OUT slot busy) for this whole try
        }
        // The same request id on every try: a late Reply to an earlier try
        // is as good as one to this try.
        auto reply = wait_reply(cmd.request_id, deadline);
        if (reply) {
            if (attempt > 0) remember_answered_retry(cmd.request_id);
            return reply;
        }
    }
    const std::string tried = " after " + std::to_string(tries) + (tries == 1 ? " try" : " tries") + " of " +
                              std::to_string(policy.timeout.count()) + " ms";
    if (!last_send)
        return Status(
            last_send.code() == StatusCode::kTimeout ? StatusCode::kTimeout : StatusCode::kDisconnected,
            "could not send " + opcode_text(opcode) + " (request " + std::to_string(cmd.request_id) + ")" +
                tried + ": " + last_send.message());
    return Status(StatusCode::kTimeout, "no reply to " + opcode_text(opcode) + " (request " +
                                            std::to_string(cmd.request_id) + ")" + tried);
}

Expected<ph::Reply> DeviceClient::command(const ph::CommandArgs& args, const CommandPolicy& policy) {
    return impl_->command(args, policy);
}

Expected<std::vector<ph::Reply>> DeviceClient::command_parts(const ph::CommandArgs& args,
                                                             const CommandPolicy& policy) {
    auto first = impl_->command(args, policy);
    if (!first) return first.status();
    // The other parts follow the first back to back: one try's time for them.
    const MonotonicUs deadline = deadline_after(policy.timeout);
    std::vector<std::optional<ph::Reply>> parts(first->part_count);
    parts.at(first->part_index) = *first;
    for (;;) {
        if (std::all_of(parts.begin(), parts.end(), [](const auto& p) { return p.has_value(); })) break;
        auto next = impl_->wait_reply(first->request_id, deadline);
        if (!next)
            return Status(StatusCode::kTimeout, opcode_text(first->opcode) + " (request " +
                                                    std::to_string(first->request_id) +
                                                    "): reply parts missing after " +
                                                    std::to_string(policy.timeout.count()) + " ms");
        if (next->part_count != parts.size() || next->part_index >= parts.size())
            return Status(StatusCode::kProtocol, opcode_text(first->opcode) + ": reply part " +
                                                     std::to_string(next->part_index) + " of " +
                                                     std::to_string(next->part_count) + ", expected " +
                                                     std::to_string(parts.size()) + " parts");
        parts[next->part_index] = *next;
    }
    std::vector<ph::Reply> out;
    out.reserve(parts.size());
    for (auto& p : parts) out.push_back(*p);
    return out;
}

Expected<ph::Reply> DeviceClient::command_ok(const ph::CommandArgs& args, const CommandPolicy& policy) {
    auto reply = impl_->command(args, policy);
    if (!reply) return reply;
    if (Status s = check_reply(*reply, impl_->last_status); !s) return s;
    return reply;
}

Expected<ph::Reply> DeviceClient::send_raw(std::span<const std::uint8_t> report, std::uint16_t request_id,
                                           std::chrono::milliseconds timeout) {
    const MonotonicUs deadline = deadline_after(timeout);
    if (Status s = impl_->send_report(report, deadline); !s)
        return Status(s.code(), "sending a raw report: " + s.message());
    auto reply = impl_->wait_reply(request_id, deadline);
    if (!reply)
        return Status(StatusCode::kTimeout, "no reply to the raw report (request " +
                                                std::to_string(request_id) + ") within " +
                                                std::to_string(timeout.count()) + " ms");
    return reply;
}

Expected<ph::InfoReply> DeviceClient::info(const CommandPolicy& policy) {
    auto reply = command_ok(ph::GetInfo{}, policy);
    if (!reply) return reply.status();
    auto decoded = ph::decode_info_reply(reply->payload_bytes());
    if (!decoded.ok()) return Status(StatusCode::kProtocol, "get-info payload: " + decoded.error().message());
    return *decoded;
}

Expected<ph::Status> DeviceClient::status(const CommandPolicy& policy) {
    const std::uint64_t before = impl_->counters.statuses;
    auto reply = command_ok(ph::GetStatus{}, policy);
    if (!reply) return reply.status();
    // The daemon sends a Status right after the Reply; one that came while
    // the command was under way is as fresh.
    if (impl_->counters.statuses > before && impl_->last_status) return *impl_->last_status;
    return wait_status([](const ph::Status&) { return true; }, policy.timeout);
}

// ---- Status ----

Expected<ph::Status> DeviceClient::wait_status(const std::function<bool(const ph::Status&)>& pred,
                                               std::chrono::milliseconds timeout) {
    const MonotonicUs deadline = deadline_after(timeout);
    for (;;) {
        const auto r = impl_->read_one(ms_left(deadline, 20), std::nullopt);
        if (r.status && pred(*impl_->last_status)) return *impl_->last_status;
        if (monotonic_now_us() >= deadline) {
            std::string last = "no Status report at all";
            if (impl_->last_status) {
                const ph::Status& s = *impl_->last_status;
                std::ostringstream os;
                os << "last state " << ph::to_string(s.state) << ", faults " << fault_names(s.fault_bits)
                   << ", progress " << s.progress_permille << " permille";
                last = os.str();
            }
            return Status(StatusCode::kTimeout, "no matching Status within " +
                                                    std::to_string(timeout.count()) + " ms (" + last + ")");
        }
    }
}

const std::optional<ph::Status>& DeviceClient::last_status() const noexcept { return impl_->last_status; }
const std::vector<ReceivedStatus>& DeviceClient::status_history() const noexcept { return impl_->statuses; }
void DeviceClient::clear_status_history() { impl_->statuses.clear(); }
void DeviceClient::keep_status_history(bool keep) {
    impl_->keep_history = keep;
    if (!keep) impl_->statuses = {};
}

void DeviceClient::on_status(StatusHandler handler) { impl_->status_handler = std::move(handler); }
void DeviceClient::on_frame(FrameHandler handler) { impl_->frame_handler = std::move(handler); }
std::vector<AssembledFrame> DeviceClient::take_frames() { return std::exchange(impl_->frames, {}); }

// ---- sessions and blobs ----

Expected<std::vector<ph::SessionEntry>> DeviceClient::list_sessions(const CommandPolicy& policy) {
    std::vector<ph::SessionEntry> out;
    for (;;) {
        const auto start = static_cast<std::uint16_t>(out.size());
        auto parts = command_parts(ph::ListSessions{start}, policy);
        if (!parts) return parts.status();
        std::uint16_t total = 0;
        for (const ph::Reply& r : *parts) {
            if (Status s = check_reply(r, impl_->last_status); !s) return s;
            auto list = ph::decode_session_list(r.payload_bytes());
            if (!list.ok())
                return Status(StatusCode::kProtocol, "list-sessions payload: " + list.error().message());
            if (list->start_index != out.size())
                return Status(StatusCode::kProtocol, "list-sessions part starts at " +
                                                         std::to_string(list->start_index) + ", expected " +
                                                         std::to_string(out.size()));
            total = list->total_sessions;
            for (const ph::SessionEntry& e : list->used_entries()) out.push_back(e);
        }
        if (out.size() >= total || out.size() == start) return out;
    }
}

Expected<ph::Reply> DeviceClient::Impl::fetch_request(std::uint32_t session, const std::string& name,
                                                      std::uint32_t offset, MonotonicUs deadline_us) {
    ph::FetchBlob request;
    request.session_id = session;
    request.offset = offset;
    const auto blob_name = ph::BlobName::from(name);
    if (!blob_name || !ph::is_valid_blob_name(name))
        return Status(
            StatusCode::kInvalidArgument,
            "blob name '" + name + "' is not 1..32 characters of [A-Za-z0-9._-] not starting with '.'");
    request.name = *blob_name;
    CommandPolicy policy;
    policy.timeout = std::chrono::milliseconds(std::max<std::int32_t>(ms_left(deadline_us, 2000), 1));
    auto reply = command(request, policy);
    if (!reply) return reply.status();
    const std::string what = "fetch-blob " + std::to_string(session) + "/" + name;
    if (reply->result == ph::ResultCode::kNotFound)
        return Status(StatusCode::kNotFound, what + ": not-found");
    if (reply->result != ph::ResultCode::kOk)
        return Status(StatusCode::kProtocol, what + ": " + check_reply(*reply, last_status).message());
    return *reply;
}

Expected<std::vector<std::uint8_t>> DeviceClient::fetch_blob(std::uint32_t session, const std::string& name,
                                                             std::chrono::milliseconds timeout,
                                                             std::span<const std::uint8_t> prefix,
                                                             const BlobProgress& progress,
                                                             const BlobSink& sink) {
    Impl& d = *impl_;
    const MonotonicUs deadline = deadline_after(timeout);
    const std::string what = "fetch-blob " + std::to_string(session) + "/" + name;
    if (prefix.size() > 0xFFFFFFFFULL)
        return Status(StatusCode::kInvalidArgument, what + ": prefix over 4 GiB");
    const auto offset = static_cast<std::uint32_t>(prefix.size());
    d.blob_id.reset();
    d.blob.reset();
    auto reply = d.fetch_request(session, name, offset, deadline);
    if (!reply) return reply.status();
    auto info = ph::decode_fetch_blob_reply(reply->payload_bytes());
    if (!info.ok()) return Status(StatusCode::kProtocol, what + ": " + info.error().message());
    if (info->total_length < offset)
        return Status(StatusCode::kProtocol, what + ": the blob has " + std::to_string(info->total_length) +
                                                 " bytes, fewer than the " + std::to_string(offset) +
                                                 " already held (it changed; fetch it from 0)");
    // Reset on every return path: chunks still in flight are then ignored.
    struct Clear {
        Impl& impl;
        ~Clear() {
            impl.blob.reset();
            impl.blob_id.reset();
        }
    } clear{d};
    d.blob.emplace();
    d.blob->offset = offset;
    d.blob->progress = &progress;
    d.blob->sink = &sink;
    d.blob->receiver.begin(*info);
    feed_prefix(d.blob->receiver, info->blob_id, prefix);
    if (offset == info->total_length) {
        // Nothing left to send: the prefix alone must be the whole blob.
        if (protocol::crc32(prefix) != info->crc32)
            return Status(StatusCode::kProtocol,
                          what + ": CRC-32 of the whole blob does not match the FetchBlobReply");
        if (progress) progress(offset, info->total_length);
        return std::vector<std::uint8_t>{};
    }
    d.blob->data.assign(info->total_length - offset, 0);
    d.blob->last_chunk_us = monotonic_now_us();
    d.blob_id = info->blob_id;
    for (;;) {
        (void)d.read_one(ms_left(deadline, 20), std::nullopt);
        if (d.blob->complete) return std::move(d.blob->data);
        if (d.blob->failed) return Status(StatusCode::kProtocol, what + ": " + d.blob->failure);
        const bool stalled = monotonic_now_us() - d.blob->last_chunk_us > kBlobStallUs;
        if (monotonic_now_us() >= deadline)
            return Status(StatusCode::kTimeout, what + ": " +
                                                    std::to_string(d.blob->receiver.resume_offset()) +
                                                    " of " + std::to_string(info->total_length) +
                                                    " bytes in " + std::to_string(timeout.count()) + " ms");
        if (!d.blob->gap && !stalled) continue;
        // Data was lost (or the transfer died): ask again from where we are.
        ++d.counters.blob_resumes;
        d.blob_id.reset();
        auto again = d.fetch_request(session, name, d.blob->receiver.resume_offset(), deadline);
        if (!again) return again.status();
        auto info2 = ph::decode_fetch_blob_reply(again->payload_bytes());
        if (!info2.ok()) return Status(StatusCode::kProtocol, what + ": " + info2.error().message());
        d.blob->gap = false;
        d.blob->last_chunk_us = monotonic_now_us();
        if (d.blob->receiver.resume(*info2)) {
            d.blob_id = info2->blob_id;
            continue;
        }
        // The file changed under us. Without a prefix, start over from 0;
        // with one, the caller's bytes are stale too: say so.
        if (offset > 0)
            return Status(
                StatusCode::kProtocol,
                what + ": the blob changed during the transfer (length or CRC-32); fetch it from 0");
        auto restart = d.fetch_request(session, name, 0, deadline);
        if (!restart) return restart.status();
        auto info3 = ph::decode_fetch_blob_reply(restart->payload_bytes());
        if (!info3.ok()) return Status(StatusCode::kProtocol, what + ": " + info3.error().message());
        d.blob->receiver.begin(*info3);
        d.blob->data.assign(info3->total_length, 0);
        d.blob->last_chunk_us = monotonic_now_us();
        d.blob_id = info3->blob_id;
        if (info3->total_length == 0) {
            if (info3->crc32 != protocol::crc32({}))
                return Status(StatusCode::kProtocol, what + ": empty blob whose CRC-32 is not 0");
            return std::vector<std::uint8_t>{};
        }
    }
}

// ---- reading ----

void DeviceClient::pump(std::chrono::milliseconds for_how_long) {
    const MonotonicUs deadline = deadline_after(for_how_long);
    while (monotonic_now_us() < deadline) (void)impl_->read_one(ms_left(deadline, 20), std::nullopt);
}

bool DeviceClient::pump_one(std::int32_t wait_ms) {
    return impl_->read_one(wait_ms, std::nullopt).got_report;
}

const std::vector<ph::Reply>& DeviceClient::stray_replies() const noexcept { return impl_->stray_replies; }
const DeviceClientCounters& DeviceClient::counters() const noexcept { return impl_->counters; }
const ph::FrameAssembler& DeviceClient::assembler() const noexcept { return impl_->assembler; }
drivers::HidEndpoint& DeviceClient::endpoint() { return *impl_->endpoint; }
std::uint16_t DeviceClient::next_request_id() noexcept { return impl_->next_request_id(); }

}  // namespace emask::host::device
