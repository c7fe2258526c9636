#include "emask/protocol/hid/reply.hpp"

#include <algorithm>
#include <optional>

#include "wire.hpp"

namespace emask::protocol::hid {
namespace {

using detail::get;
using detail::put;

// Offsets (docs/protocol.md §1.6).
constexpr std::size_t kRequestId = 1;
constexpr std::size_t kOpcodeAt = 3;
constexpr std::size_t kResult = 4;
constexpr std::size_t kPartIndex = 5;
constexpr std::size_t kPartCount = 6;
constexpr std::size_t kPayloadLength = 7;
constexpr std::size_t kPayload = 9;
static_assert(kPayload == kReplyHeaderBytes);

// The fields a decoder validates, shared with the encoder.
std::optional<DecodeError> check(std::uint8_t opcode, std::uint8_t result, std::uint8_t part_index,
                                 std::uint8_t part_count, std::size_t payload_length, ReportSize size) {
    if (result > kMaxResultCode) return fail(ErrorCode::kFieldOutOfRange, "Reply.result", kResult);
    const auto code = static_cast<ResultCode>(result);
    const bool echo_any = code == ResultCode::kUnknownOpcode || code == ResultCode::kMalformed;
    if (!echo_any && !is_known_opcode(opcode))
        return fail(ErrorCode::kUnknownOpcode, "Reply.opcode", kOpcodeAt);
    if (part_count == 0) return fail(ErrorCode::kFieldOutOfRange, "Reply.part_count", kPartCount);
    if (part_index >= part_count) return fail(ErrorCode::kInconsistent, "Reply.part_index", kPartIndex);
    if (payload_length > reply_payload_capacity(size)) {
        return fail(ErrorCode::kInconsistent, "Reply.payload_length", kPayloadLength);
    }
    return std::nullopt;
}

}  // namespace

const char* to_string(ResultCode code) noexcept {
    switch (code) {
        case ResultCode::kOk: return "ok";
        case ResultCode::kBadState: return "bad-state";
        case ResultCode::kBadArgument: return "bad-argument";
        case ResultCode::kUnknownOpcode: return "unknown-opcode";
        case ResultCode::kMalformed: return "malformed";
        case ResultCode::kBusy: return "busy";
        case ResultCode::kNotFound: return "not-found";
        case ResultCode::kStorageError: return "storage-error";
        case ResultCode::kFaultActive: return "fault-active";
        case ResultCode::kLimited: return "limited";
        case ResultCode::kInternalError: return "internal-error";
    }
    return "unknown";
}

bool operator==(const Reply& a, const Reply& b) noexcept {
    return a.request_id == b.request_id && a.opcode == b.opcode && a.result == b.result &&
           a.part_index == b.part_index && a.part_count == b.part_count &&
           a.payload_length == b.payload_length &&
           std::equal(a.payload.begin(), a.payload.begin() + a.payload_length, b.payload.begin());
}

Result<Reply> decode_reply(ByteSpan report) {
    const auto size = detail::check_report(report, ReportId::kReply, "Reply", "Reply.report_id");
    if (!size) return size.error();

    const std::uint16_t length = get<std::uint16_t>(report, kPayloadLength);
    if (auto e = check(report[kOpcodeAt], report[kResult], report[kPartIndex], report[kPartCount], length,
                       *size)) {
        return *e;
    }
    Reply r;
    r.request_id = get<std::uint16_t>(report, kRequestId);
    r.opcode = static_cast<Opcode>(report[kOpcodeAt]);
    r.result = static_cast<ResultCode>(report[kResult]);
    r.part_index = report[kPartIndex];
    r.part_count = report[kPartCount];
    r.payload_length = length;
    const ByteSpan payload = report.subspan(kPayload, length);
    std::copy(payload.begin(), payload.end(), r.payload.begin());

    const std::size_t pad = detail::first_nonzero(report, kPayload + length);
    if (pad != report.size()) return fail(ErrorCode::kBadMagic, "Reply.padding", pad);
    return r;
}

Result<std::size_t> encode(const Reply& r, MutableByteSpan report) {
    const auto size = detail::begin_report(report, ReportId::kReply, "Reply");
    if (!size) return size.error();
    if (auto e = check(static_cast<std::uint8_t>(r.opcode), static_cast<std::uint8_t>(r.result), r.part_index,
                       r.part_count, r.payload_length, *size)) {
        return *e;
    }
    put<std::uint16_t>(report, kRequestId, r.request_id);
    report[kOpcodeAt] = static_cast<std::uint8_t>(r.opcode);
    report[kResult] = static_cast<std::uint8_t>(r.result);
    report[kPartIndex] = r.part_index;
    report[kPartCount] = r.part_count;
    put<std::uint16_t>(report, kPayloadLength, r.payload_length);
    std::copy_n(r.payload.begin(), r.payload_length, report.begin() + kPayload);
    return report.size();
}

}  // namespace emask::protocol::hid
