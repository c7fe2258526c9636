#include "device_client.hpp"

#include <algorithm>
#include <map>
#include <sstream>
#include <thread>
#include <utility>
#include <variant>

#include "emask/protocol/crc32.hpp"
#include "emask/protocol/hid/blob_chunk.hpp"
#include "emask/protocol/hid/input_report.hpp"

namespace emask::firmware::daemon::testing {
namespace {

namespace ph = protocol::hid;
using drivers::monotonic_now_us;
using drivers::MonotonicUs;
using drivers::Status;
using drivers::StatusCode;

// Enough for any frame the daemon may send (the tracker's capacity is far below).
constexpr std::size_t kSpotStorage = 4096;
// Chunks that stop arriving for this long mean the transfer was lost.
constexpr MonotonicUs kBlobStallUs = 1'000'000;

MonotonicUs deadline_after(std::chrono::milliseconds timeout) {
    return monotonic_now_us() + static_cast<MonotonicUs>(timeout.count()) * 1000;
}

std::int32_t ms_left(MonotonicUs deadline_us, std::int32_t cap_ms) {
    const MonotonicUs now = monotonic_now_us();
    if (now >= deadline_us) return 0;
    return static_cast<std::int32_t>(std::min<MonotonicUs>((deadline_us - now) / 1000 + 1, cap_ms));
}

std::string opcode_text(ph::Opcode opcode) {
    const char* name = ph::to_string(opcode);
    std::ostringstream os;
    os << name;
    if (std::string_view(name) == "unknown") os << " (0x" << std::hex << static_cast<int>(opcode) << ")";
    return os.str();
}

}  // namespace

drivers::Expected<DeviceClient> DeviceClient::connect(const std::string& hidsock_path,
                                                      std::chrono::milliseconds timeout) {
    const MonotonicUs deadline = deadline_after(timeout);
    for (;;) {
        auto opened = drivers::open_hid_host_endpoint("hidsock:" + hidsock_path, "test host");
        if (opened) return DeviceClient(std::move(*opened));
        // kNotFound: the daemon's device end is not on the link yet.
        if (opened.status().code() != StatusCode::kNotFound || monotonic_now_us() >= deadline)
            return Status(opened.status().code(), "host end of " + hidsock_path + " (after " +
                                                      std::to_string(timeout.count()) +
                                                      " ms): " + opened.status().message());
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
}

DeviceClient::DeviceClient(std::unique_ptr<drivers::HidEndpoint> endpoint)
    : endpoint_(std::move(endpoint)),
      rx_(2048),
      spot_storage_(std::make_unique<std::vector<ph::SpotRecord>>(kSpotStorage)),
      assembler_(std::make_unique<ph::FrameAssembler>(std::span<ph::SpotRecord>(*spot_storage_))) {}

DeviceClient::DeviceClient(DeviceClient&&) noexcept = default;
DeviceClient& DeviceClient::operator=(DeviceClient&&) noexcept = default;
DeviceClient::~DeviceClient() = default;

Status DeviceClient::send_report(std::span<const std::uint8_t> report, MonotonicUs deadline_us) {
    Status last(StatusCode::kTimeout, "not sent");
    for (;;) {
        last = endpoint_->send(report, 5);
        if (last) {
            ++counters_.commands_sent;
            return last;
        }
        if (last.code() == StatusCode::kInvalidArgument) return last;
        if (last.code() != StatusCode::kTimeout) ++counters_.link_errors;
        if (monotonic_now_us() >= deadline_us) return last;
        // Keep reading while the OUT slot is busy or the link is down.
        (void)read_one(2, std::nullopt);
    }
}

std::optional<ph::Reply> DeviceClient::read_one(std::int32_t wait_ms, std::optional<std::uint16_t> want) {
    auto got = endpoint_->receive(rx_, wait_ms);
    if (!got) {
        if (got.status().code() != StatusCode::kTimeout) {
            // Unplugged or the daemon is gone: the endpoint reconnects by
            // itself on later calls; do not spin meanwhile.
            ++counters_.link_errors;
            std::this_thread::sleep_for(std::chrono::milliseconds(std::clamp(wait_ms, 1, 20)));
        }
        return std::nullopt;
    }
    ++counters_.reports;
    const MonotonicUs now = monotonic_now_us();
    auto decoded = ph::decode_input_report(std::span<const std::uint8_t>(rx_.data(), *got));
    if (!decoded) {
        ++counters_.undecodable;
        return std::nullopt;
    }
    if (auto* status = std::get_if<ph::Status>(&*decoded)) {
        ++counters_.statuses;
        last_status_ = *status;
        statuses_.push_back({*status, now});
        return std::nullopt;
    }
    if (auto* part = std::get_if<ph::CentroidFrame>(&*decoded)) {
        ++counters_.frame_parts;
        if (assembler_->accept(*part) == ph::FrameAssembler::Outcome::kFrameComplete) {
            ++counters_.frames;
            const auto spots = assembler_->spots();
            frames_.push_back({assembler_->header(), {spots.begin(), spots.end()}, now});
        }
        return std::nullopt;
    }
    if (auto* chunk = std::get_if<ph::BlobChunk>(&*decoded)) {
        ++counters_.blob_chunks;
        if (!blob_ || blob_->complete || blob_->failed || !blob_id_ || chunk->blob_id != *blob_id_) {
            ++counters_.blob_chunks_ignored;
            return std::nullopt;
        }
        blob_->last_chunk_us = now;
        const auto outcome = blob_->receiver.accept(*chunk);
        using O = ph::BlobReceiver::Outcome;
        if (outcome == O::kAppended || outcome == O::kComplete || outcome == O::kCrcMismatch) {
            std::copy(chunk->data.begin(), chunk->data.begin() + chunk->length,
                      blob_->data.begin() + chunk->offset);
        }
        if (outcome == O::kComplete) blob_->complete = true;
        if (outcome == O::kCrcMismatch) {
            blob_->failed = true;
            blob_->failure = "CRC-32 of the whole blob does not match the FetchBlobReply";
        }
        if (outcome == O::kOverrun) {
            blob_->failed = true;
            blob_->failure = "chunk at offset " + std::to_string(chunk->offset) + " runs past the blob's end";
        }
        if (outcome == O::kGap) blob_->gap = true;
        if (outcome == O::kNotOurs) ++counters_.blob_chunks_ignored;
        return std::nullopt;
    }
    const ph::Reply& reply = std::get<ph::Reply>(*decoded);
    ++counters_.replies;
    if (want && reply.request_id == *want) return reply;
    ++counters_.stray_replies;
    stray_replies_.push_back(reply);
    return std::nullopt;
}

drivers::Expected<ph::Reply> DeviceClient::wait_reply(std::uint16_t request_id, ph::Opcode opcode,
                                                      MonotonicUs deadline_us) {
    for (;;) {
        if (auto reply = read_one(ms_left(deadline_us, 20), request_id)) return *reply;
        if (monotonic_now_us() >= deadline_us)
            return Status(StatusCode::kTimeout, "no reply to " + opcode_text(opcode) + " (request " +
                                                    std::to_string(request_id) + ") in time");
    }
}

drivers::Expected<ph::Reply> DeviceClient::command(const ph::CommandArgs& args,
                                                   std::chrono::milliseconds timeout) {
    const MonotonicUs deadline = deadline_after(timeout);
    const ph::Command cmd{next_request_id(), args};
    std::vector<std::uint8_t> report(endpoint_->report_bytes());
    if (auto encoded = ph::encode(cmd, report); !encoded)
        return Status(StatusCode::kInvalidArgument,
                      opcode_text(ph::opcode_of(args)) + ": " + encoded.error().message());
    if (Status s = send_report(report, deadline); !s)
        return Status(s.code(), "sending " + opcode_text(ph::opcode_of(args)) + ": " + s.message());
    return wait_reply(cmd.request_id, ph::opcode_of(args), deadline);
}

drivers::Expected<std::vector<ph::Reply>> DeviceClient::command_parts(const ph::CommandArgs& args,
                                                                      std::chrono::milliseconds timeout) {
    const MonotonicUs deadline = deadline_after(timeout);
    auto first = command(args, timeout);
    if (!first) return first.status();
    std::vector<std::optional<ph::Reply>> parts(first->part_count);
    parts.at(first->part_index) = *first;
    for (;;) {
        if (std::all_of(parts.begin(), parts.end(), [](const auto& p) { return p.has_value(); })) break;
        auto next = wait_reply(first->request_id, first->opcode, deadline);
        if (!next) return next.status();
        if (next->part_count != parts.size() || next->part_index >= parts.size())
            return Status(StatusCode::kProtocol, "reply part " + std::to_string(next->part_index) + " of " +
                                                     std::to_string(next->part_count) + ", expected " +
                                                     std::to_string(parts.size()) + " parts");
        parts[next->part_index] = *next;
    }
    std::vector<ph::Reply> out;
    for (auto& p : parts) out.push_back(*p);
    return out;
}

drivers::Expected<ph::Reply> DeviceClient::send_raw(std::span<const std::uint8_t> report,
                                                    std::uint16_t request_id,
                                                    std::chrono::milliseconds timeout) {
    const MonotonicUs deadline = deadline_after(timeout);
    if (Status s = send_report(report, deadline); !s)
        return Status(s.code(), "sending a raw report: " + s.message());
    return wait_reply(request_id, static_cast<ph::Opcode>(report.size() > 3 ? report[3] : 0), deadline);
}

drivers::Expected<ph::Status> DeviceClient::wait_status(const std::function<bool(const ph::Status&)>& pred,
                                                        std::chrono::milliseconds timeout) {
    const MonotonicUs deadline = deadline_after(timeout);
    std::size_t seen = statuses_.size();
    for (;;) {
        (void)read_one(ms_left(deadline, 20), std::nullopt);
        for (; seen < statuses_.size(); ++seen)
            if (pred(statuses_[seen].status)) return statuses_[seen].status;
        if (monotonic_now_us() >= deadline) {
            std::string last = "no Status report at all";
            if (last_status_) {
                std::ostringstream os;
                os << "last state " << ph::to_string(last_status_->state) << ", fault bits 0x" << std::hex
                   << last_status_->fault_bits << std::dec << ", progress " << last_status_->progress_permille
                   << " permille";
                last = os.str();
            }
            return Status(StatusCode::kTimeout, "no matching Status within " +
                                                    std::to_string(timeout.count()) + " ms (" + last + ")");
        }
    }
}

std::vector<AssembledFrame> DeviceClient::take_frames() { return std::exchange(frames_, {}); }

void DeviceClient::pump(std::chrono::milliseconds for_how_long) {
    const MonotonicUs deadline = deadline_after(for_how_long);
    while (monotonic_now_us() < deadline) (void)read_one(ms_left(deadline, 20), std::nullopt);
}

drivers::Expected<std::vector<ph::SessionEntry>> DeviceClient::list_sessions(
    std::chrono::milliseconds timeout) {
    std::vector<ph::SessionEntry> out;
    for (;;) {
        const auto start = static_cast<std::uint16_t>(out.size());
        auto parts = command_parts(ph::ListSessions{start}, timeout);
        if (!parts) return parts.status();
        std::uint16_t total = 0;
        for (const ph::Reply& r : *parts) {
            if (r.result != ph::ResultCode::kOk)
                return Status(StatusCode::kProtocol,
                              std::string("list-sessions answered ") + ph::to_string(r.result));
            auto list = ph::decode_session_list(r.payload_bytes());
            if (!list)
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

drivers::Expected<ph::Reply> DeviceClient::fetch_request(std::uint32_t session, const std::string& name,
                                                         std::uint32_t offset, MonotonicUs deadline_us) {
    ph::FetchBlob request;
    request.session_id = session;
    request.offset = offset;
    const auto blob_name = ph::BlobName::from(name);
    if (!blob_name) return Status(StatusCode::kInvalidArgument, "blob name " + name + " is too long");
    request.name = *blob_name;
    const auto left_ms = static_cast<std::int64_t>(ms_left(deadline_us, 60'000));
    auto reply = command(request, std::chrono::milliseconds(std::max<std::int64_t>(left_ms, 1)));
    if (!reply) return reply.status();
    const std::string what = "fetch-blob " + std::to_string(session) + "/" + name;
    if (reply->result == ph::ResultCode::kNotFound)
        return Status(StatusCode::kNotFound, what + ": not-found");
    if (reply->result != ph::ResultCode::kOk)
        return Status(StatusCode::kProtocol, what + ": " + ph::to_string(reply->result));
    return *reply;
}

drivers::Expected<std::vector<std::uint8_t>> DeviceClient::fetch_blob(std::uint32_t session,
                                                                      const std::string& name,
                                                                      std::chrono::milliseconds timeout) {
    const MonotonicUs deadline = deadline_after(timeout);
    const std::string what = "fetch-blob " + std::to_string(session) + "/" + name;
    blob_id_.reset();
    auto reply = fetch_request(session, name, 0, deadline);
    if (!reply) return reply.status();
    auto info = ph::decode_fetch_blob_reply(reply->payload_bytes());
    if (!info) return Status(StatusCode::kProtocol, what + ": " + info.error().message());
    if (info->total_length == 0) {
        if (info->crc32 != protocol::crc32({}))
            return Status(StatusCode::kProtocol, what + ": empty blob, CRC not 0");
        return std::vector<std::uint8_t>{};
    }
    blob_.emplace();
    blob_->receiver.begin(*info);
    blob_->data.assign(info->total_length, 0);
    blob_->last_chunk_us = monotonic_now_us();
    blob_id_ = info->blob_id;
    for (;;) {
        (void)read_one(ms_left(deadline, 20), std::nullopt);
        if (blob_->complete) return std::exchange(blob_, std::nullopt)->data;
        if (blob_->failed) {
            const std::string why = blob_->failure;
            blob_.reset();
            return Status(StatusCode::kProtocol, what + ": " + why);
        }
        const bool stalled = monotonic_now_us() - blob_->last_chunk_us > kBlobStallUs;
        if (monotonic_now_us() >= deadline) {
            const auto got = blob_->receiver.resume_offset();
            blob_.reset();
            return Status(StatusCode::kTimeout, what + ": " + std::to_string(got) + " of " +
                                                    std::to_string(info->total_length) + " bytes in " +
                                                    std::to_string(timeout.count()) + " ms");
        }
        if (!blob_->gap && !stalled) continue;
        // Data was lost (or the transfer died): ask again from where we are.
        ++counters_.blob_resumes;
        blob_id_.reset();
        auto again = fetch_request(session, name, blob_->receiver.resume_offset(), deadline);
        if (!again) {
            blob_.reset();
            return again.status();
        }
        auto info2 = ph::decode_fetch_blob_reply(again->payload_bytes());
        if (!info2) {
            blob_.reset();
            return Status(StatusCode::kProtocol, what + ": " + info2.error().message());
        }
        blob_->gap = false;
        blob_->last_chunk_us = monotonic_now_us();
        if (blob_->receiver.resume(*info2)) {
            blob_id_ = info2->blob_id;
            continue;
        }
        // The file changed: start over. The device is already sending from
        // the resume offset, so ask for 0 explicitly.
        auto restart = fetch_request(session, name, 0, deadline);
        if (!restart) {
            blob_.reset();
            return restart.status();
        }
        auto info3 = ph::decode_fetch_blob_reply(restart->payload_bytes());
        if (!info3) {
            blob_.reset();
            return Status(StatusCode::kProtocol, what + ": " + info3.error().message());
        }
        blob_->receiver.begin(*info3);
        blob_->data.assign(info3->total_length, 0);
        blob_->last_chunk_us = monotonic_now_us();
        blob_id_ = info3->blob_id;
        if (info3->total_length == 0) return std::exchange(blob_, std::nullopt)->data;
    }
}

}  // namespace emask::firmware::daemon::testing
