#include "emask/protocol/hid/reply_payloads.hpp"

#include <algorithm>
#include <optional>
#include <string_view>

#include "wire.hpp"

namespace emask::protocol::hid {
namespace {

using detail::get;
using detail::put;

// InfoReply offsets (docs/protocol.md §1.7.1).
constexpr std::size_t kInfoVersion = 0;
constexpr std::size_t kInfoReportSize = 2;
constexpr std::size_t kInfoCapabilities = 4;
constexpr std::size_t kInfoMaxSpots = 8;
constexpr std::size_t kInfoFirmware = 10;
constexpr std::size_t kInfoBoard = kInfoFirmware + kInfoTextChars;
static_assert(kInfoBoard + kInfoTextChars == kInfoReplyBytes);

// SessionList offsets (§1.7.2); entry offsets are relative to the entry.
constexpr std::size_t kListStart = 0;
constexpr std::size_t kListTotal = 2;
constexpr std::size_t kListCount = 4;
constexpr std::size_t kEntrySession = 0;
constexpr std::size_t kEntryKind = 4;
constexpr std::size_t kEntryFlags = 5;
constexpr std::size_t kEntryCreated = 6;
constexpr std::size_t kEntryBytes = 14;
constexpr std::size_t kEntryFiles = 18;
static_assert(kListCount + 1 == kSessionListHeaderBytes && kEntryFiles + 2 == kSessionEntryBytes);
constexpr std::uint8_t kEntryComplete = 0x01;

constexpr std::size_t entry_offset(std::size_t i) { return kSessionListHeaderBytes + i * kSessionEntryBytes; }

// FetchBlobReply offsets (§1.7.3).
constexpr std::size_t kBlobId = 0;
constexpr std::size_t kBlobLength = 2;
constexpr std::size_t kBlobCrc = 6;
static_assert(kBlobCrc + 4 == kFetchBlobReplyBytes);

constexpr bool printable(char c) { return c >= 0x20 && c <= 0x7E; }

bool printable(std::string_view s) {
    return std::all_of(s.begin(), s.end(), [](char c) { return printable(c); });
}

// A NUL-padded printable text field of `field.size()` bytes at payload offset `at`.
Result<InfoText> read_text(ByteSpan field, std::size_t at, const char* name) {
    const auto nul = static_cast<std::size_t>(std::find(field.begin(), field.end(), 0) - field.begin());
    const std::size_t pad = detail::first_nonzero(field, nul);
    if (pad != field.size()) return fail(ErrorCode::kBadMagic, name, at + pad);
    const std::string_view text(reinterpret_cast<const char*>(field.data()), nul);
    if (!printable(text)) return fail(ErrorCode::kFieldOutOfRange, name, at);
    return *InfoText::from(text);
}

std::optional<DecodeError> check(const InfoReply& info) {
    if (!report_size_for_length(static_cast<std::size_t>(info.report_size))) {
        return fail(ErrorCode::kFieldOutOfRange, "InfoReply.report_size", kInfoReportSize);
    }
    if (info.capabilities & ~capability::kAll) {
        return fail(ErrorCode::kBadMagic, "InfoReply.capabilities", kInfoCapabilities);
    }
    if (!printable(info.firmware_version.view())) {
        return fail(ErrorCode::kFieldOutOfRange, "InfoReply.firmware_version", kInfoFirmware);
    }
    if (!printable(info.board_name.view())) {
        return fail(ErrorCode::kFieldOutOfRange, "InfoReply.board_name", kInfoBoard);
    }
    return std::nullopt;
}

std::optional<DecodeError> check_header(const SessionList& list) {
    if (list.count > kMaxSessionEntries)
        return fail(ErrorCode::kInconsistent, "SessionList.count", kListCount);
    if (std::size_t{list.start_index} + list.count > list.total_sessions) {
        return fail(ErrorCode::kInconsistent, "SessionList.start_index", kListStart);
    }
    return std::nullopt;
}

std::optional<DecodeError> check(const SessionEntry& e, std::size_t at) {
    if (e.session_id == 0)
        return fail(ErrorCode::kFieldOutOfRange, "SessionEntry.session_id", at + kEntrySession);
    if (static_cast<std::uint8_t>(e.kind) > static_cast<std::uint8_t>(SessionKind::kTrack)) {
        return fail(ErrorCode::kFieldOutOfRange, "SessionEntry.kind", at + kEntryKind);
    }
    return std::nullopt;
}

Result<Reply> reply_with(std::uint16_t request_id, Opcode opcode, ResultCode result, std::uint8_t part_index,
                         std::uint8_t part_count) {
    Reply r;
    r.request_id = request_id;
    r.opcode = opcode;
    r.result = result;
    r.part_index = part_index;
    r.part_count = part_count;
    return r;
}

template <typename Payload>
Result<Reply> fill(Result<Reply> reply, const Payload& payload) {
    if (!reply) return reply;
    auto n = encode(payload, MutableByteSpan(reply->payload));
    if (!n) return n.error();
    reply->payload_length = static_cast<std::uint16_t>(*n);
    return reply;
}

}  // namespace

bool operator==(const SessionList& a, const SessionList& b) noexcept {
    return a.start_index == b.start_index && a.total_sessions == b.total_sessions && a.count == b.count &&
           std::equal(a.entries.begin(), a.entries.begin() + a.count, b.entries.begin());
}

Result<InfoReply> decode_info_reply(ByteSpan p) {
    if (p.size() != kInfoReplyBytes) return fail(ErrorCode::kWrongLength, "InfoReply", p.size());
    InfoReply info;
    info.protocol_version = get<std::uint16_t>(p, kInfoVersion);
    info.report_size = static_cast<ReportSize>(get<std::uint16_t>(p, kInfoReportSize));
    info.capabilities = get<std::uint32_t>(p, kInfoCapabilities);
    info.max_spots = get<std::uint16_t>(p, kInfoMaxSpots);
    if (auto e = check(info)) return *e;  // texts are checked as they are read
    auto firmware =
        read_text(p.subspan(kInfoFirmware, kInfoTextChars), kInfoFirmware, "InfoReply.firmware_version");
    if (!firmware) return firmware.error();
    auto board = read_text(p.subspan(kInfoBoard, kInfoTextChars), kInfoBoard, "InfoReply.board_name");
    if (!board) return board.error();
    info.firmware_version = *firmware;
    info.board_name = *board;
    return info;
}

Result<std::size_t> encode(const InfoReply& info, MutableByteSpan out) {
    if (out.size() < kInfoReplyBytes) return fail(ErrorCode::kWrongLength, "InfoReply", out.size());
    if (auto e = check(info)) return *e;
    std::fill_n(out.begin(), kInfoReplyBytes, std::uint8_t{0});
    put<std::uint16_t>(out, kInfoVersion, info.protocol_version);
    put<std::uint16_t>(out, kInfoReportSize, static_cast<std::uint16_t>(info.report_size));
    put<std::uint32_t>(out, kInfoCapabilities, info.capabilities);
    put<std::uint16_t>(out, kInfoMaxSpots, info.max_spots);
    const std::string_view firmware = info.firmware_version.view();
    const std::string_view board = info.board_name.view();
    std::copy(firmware.begin(), firmware.end(), out.begin() + kInfoFirmware);
    std::copy(board.begin(), board.end(), out.begin() + kInfoBoard);
    return kInfoReplyBytes;
}

Result<SessionList> decode_session_list(ByteSpan p) {
    if (p.size() < kSessionListHeaderBytes) return fail(ErrorCode::kWrongLength, "SessionList", p.size());
    SessionList list;
    list.start_index = get<std::uint16_t>(p, kListStart);
    list.total_sessions = get<std::uint16_t>(p, kListTotal);
    list.count = p[kListCount];
    if (auto e = check_header(list)) return *e;
    if (p.size() != entry_offset(list.count))
        return fail(ErrorCode::kInconsistent, "SessionList.count", kListCount);
    for (std::size_t i = 0; i < list.count; ++i) {
        const std::size_t at = entry_offset(i);
        const ByteSpan rec = p.subspan(at, kSessionEntryBytes);
        const std::uint8_t flags = rec[kEntryFlags];
        if (flags & ~kEntryComplete)
            return fail(ErrorCode::kBadMagic, "SessionEntry.flags", at + kEntryFlags);
        SessionEntry& e = list.entries[i];
        e.session_id = get<std::uint32_t>(rec, kEntrySession);
        e.kind = static_cast<SessionKind>(rec[kEntryKind]);
        e.complete = (flags & kEntryComplete) != 0;
        e.created_unix_us = get<std::uint64_t>(rec, kEntryCreated);
        e.total_bytes = get<std::uint32_t>(rec, kEntryBytes);
        e.file_count = get<std::uint16_t>(rec, kEntryFiles);
        if (auto bad = check(e, at)) return *bad;
    }
    return list;
}

Result<std::size_t> encode(const SessionList& list, MutableByteSpan out) {
    if (auto e = check_header(list)) return *e;
    const std::size_t length = entry_offset(list.count);
    if (out.size() < length) return fail(ErrorCode::kWrongLength, "SessionList", out.size());
    put<std::uint16_t>(out, kListStart, list.start_index);
    put<std::uint16_t>(out, kListTotal, list.total_sessions);
    out[kListCount] = list.count;
    for (std::size_t i = 0; i < list.count; ++i) {
        const std::size_t at = entry_offset(i);
        const SessionEntry& e = list.entries[i];
        if (auto bad = check(e, at)) return *bad;
        const MutableByteSpan rec = out.subspan(at, kSessionEntryBytes);
        put<std::uint32_t>(rec, kEntrySession, e.session_id);
        rec[kEntryKind] = static_cast<std::uint8_t>(e.kind);
        rec[kEntryFlags] = e.complete ? kEntryComplete : 0;
        put<std::uint64_t>(rec, kEntryCreated, e.created_unix_us);
        put<std::uint32_t>(rec, kEntryBytes, e.total_bytes);
        put<std::uint16_t>(rec, kEntryFiles, e.file_count);
    }
    return length;
}

Result<FetchBlobReply> decode_fetch_blob_reply(ByteSpan p) {
    if (p.size() != kFetchBlobReplyBytes) return fail(ErrorCode::kWrongLength, "FetchBlobReply", p.size());
    FetchBlobReply r;
    r.blob_id = get<std::uint16_t>(p, kBlobId);
    r.total_length = get<std::uint32_t>(p, kBlobLength);
    r.crc32 = get<std::uint32_t>(p, kBlobCrc);
    return r;
}

Result<std::size_t> encode(const FetchBlobReply& r, MutableByteSpan out) {
    if (out.size() < kFetchBlobReplyBytes) return fail(ErrorCode::kWrongLength, "FetchBlobReply", out.size());
    put<std::uint16_t>(out, kBlobId, r.blob_id);
    put<std::uint32_t>(out, kBlobLength, r.total_length);
    put<std::uint32_t>(out, kBlobCrc, r.crc32);
    return kFetchBlobReplyBytes;
}

Result<Reply> make_reply(std::uint16_t request_id, Opcode opcode, ResultCode result,
                         const InfoReply& payload) {
    return fill(reply_with(request_id, opcode, result, 0, 1), payload);
}

Result<Reply> make_reply(std::uint16_t request_id, Opcode opcode, ResultCode result,
                         const FetchBlobReply& payload) {
    return fill(reply_with(request_id, opcode, result, 0, 1), payload);
}

Result<Reply> make_reply(std::uint16_t request_id, ResultCode result, const SessionList& payload,
                         std::uint8_t part_index, std::uint8_t part_count) {
    return fill(reply_with(request_id, Opcode::kListSessions, result, part_index, part_count), payload);
}

}  // namespace emask::protocol::hid
