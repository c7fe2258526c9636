// Typed Reply payloads: get-info (InfoReply), list-sessions (SessionList) and
// fetch-blob (FetchBlobReply). Every other opcode answers with an empty
// payload. Offsets in errors are relative to the start of the payload.
// Layouts: docs/protocol.md §1.7.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "emask/protocol/bytes.hpp"
#include "emask/protocol/error.hpp"
#include "emask/protocol/hid/capacity.hpp"
#include "emask/protocol/hid/fixed_string.hpp"
#include "emask/protocol/hid/reply.hpp"
#include "emask/protocol/hid/report.hpp"

namespace emask::protocol::hid {

// InfoReply.capabilities bits.
namespace capability {
inline constexpr std::uint32_t kScan = 1U << 0;        // turntable + line light scanning
inline constexpr std::uint32_t kTrack = 1U << 1;       // spot tracking
inline constexpr std::uint32_t kLightCoax = 1U << 2;   // coaxial light channel
inline constexpr std::uint32_t kLightPhoto = 1U << 3;  // photo light channel
inline constexpr std::uint32_t kLightLine = 1U << 4;   // line laser channel
inline constexpr std::uint32_t kStorage = 1U << 5;     // sessions are stored and can be fetched
inline constexpr std::uint32_t kStrobe = 1U << 6;      // lights can strobe in sync with exposure
inline constexpr std::uint32_t kAll = (1U << 7) - 1;
}  // namespace capability

// Text fields of InfoReply: printable ASCII (0x20..0x7E), NUL-padded.
inline constexpr std::size_t kInfoTextChars = 16;
using InfoText = FixedString<kInfoTextChars>;

// Frozen across protocol versions (see kProtocolVersion).
struct InfoReply {
    std::uint16_t protocol_version = kProtocolVersion;
    ReportSize report_size = ReportSize::kFullSpeed;  // N the device's gadget uses
    std::uint32_t capabilities = 0;                   // capability::* bits, reserved bits zero
    std::uint16_t max_spots = 0;                      // tracker capacity, spots per frame
    InfoText firmware_version;                        // e.g. "0.1.0"
    InfoText board_name;                              // e.g. "rock-4c-plus"
    friend bool operator==(const InfoReply&, const InfoReply&) = default;
};

enum class SessionKind : std::uint8_t { kScan = 0, kTrack = 1 };

struct SessionEntry {
    std::uint32_t session_id = 1;  // != 0
    SessionKind kind = SessionKind::kScan;
    bool complete = false;              // flags bit 0: the session ended normally
    std::uint64_t created_unix_us = 0;  // device wall clock (CLOCK_REALTIME) at creation, µs since 1970 UTC
    std::uint32_t total_bytes = 0;      // sum of the session's file sizes
    std::uint16_t file_count = 0;
    friend bool operator==(const SessionEntry&, const SessionEntry&) = default;
};

// Sessions [start_index, start_index + count) of total_sessions. Each Reply
// part of a list-sessions answer carries one self-contained SessionList.
struct SessionList {
    std::uint16_t start_index = 0;
    std::uint16_t total_sessions = 0;  // start_index + count <= total_sessions
    std::uint8_t count = 0;            // <= session_entries_per_reply(size)
    std::array<SessionEntry, kMaxSessionEntries> entries{};

    std::span<const SessionEntry> used_entries() const noexcept { return {entries.data(), count}; }
};
bool operator==(const SessionList& a, const SessionList& b) noexcept;

// Sent before the BlobChunk reports of a fetch-blob: the whole blob's length
// and CRC-32 (crc32.hpp), whatever offset was asked for.
struct FetchBlobReply {
    std::uint16_t blob_id = 0;       // tags this transfer's BlobChunk reports
    std::uint32_t total_length = 0;  // bytes in the whole blob
    std::uint32_t crc32 = 0;         // CRC-32 of the whole blob
    friend bool operator==(const FetchBlobReply&, const FetchBlobReply&) = default;
};

// Decoders take exactly the payload (Reply::payload_bytes()).
// InfoReply errors: kWrongLength (length != 42); kFieldOutOfRange
// (report_size not 64/1024, text not printable ASCII); kBadMagic (reserved
// capability bits, bytes after a text's NUL not zero).
Result<InfoReply> decode_info_reply(ByteSpan payload);
// SessionList errors: kWrongLength (shorter than 5); kInconsistent (count >
// kMaxSessionEntries, length != 5 + 20 * count, start_index + count >
// total_sessions); kFieldOutOfRange (session id 0, kind); kBadMagic (reserved flags).
Result<SessionList> decode_session_list(ByteSpan payload);
// FetchBlobReply errors: kWrongLength (length != 10).
Result<FetchBlobReply> decode_fetch_blob_reply(ByteSpan payload);

// Encoders write the payload to the start of `out` and return its length.
// Errors: kWrongLength if `out` is too small; the decoders' value checks.
Result<std::size_t> encode(const InfoReply& info, MutableByteSpan out);
Result<std::size_t> encode(const SessionList& list, MutableByteSpan out);
Result<std::size_t> encode(const FetchBlobReply& reply, MutableByteSpan out);

// A Reply (part 0 of 1) carrying `payload`. Errors: as the payload encoder.
Result<Reply> make_reply(std::uint16_t request_id, Opcode opcode, ResultCode result,
                         const InfoReply& payload);
Result<Reply> make_reply(std::uint16_t request_id, Opcode opcode, ResultCode result,
                         const FetchBlobReply& payload);
// One part of a list-sessions answer.
Result<Reply> make_reply(std::uint16_t request_id, ResultCode result, const SessionList& payload,
                         std::uint8_t part_index, std::uint8_t part_count);

}  // namespace emask::protocol::hid
