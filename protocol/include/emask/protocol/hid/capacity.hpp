// Layout sizes and the capacity arithmetic derived from them: how many records
// of each kind fit one report, how many reports a frame of M spots needs, and
// the highest frame rate a given polling interval allows.
//
// Everything here is constexpr so that docs/protocol.md's capacity table, the
// CLI (`emask protocol capacity`) and the codecs use the same numbers.
#pragma once

#include <cstddef>
#include <cstdint>

#include "emask/protocol/hid/report.hpp"

namespace emask::protocol::hid {

// Byte counts of the fixed parts of each report (all include the id byte).
inline constexpr std::size_t kCentroidHeaderBytes = 26;
inline constexpr std::size_t kSpotRecordBytes = 14;
inline constexpr std::size_t kStatusBytes = 32;  // the rest of the report is zero padding
inline constexpr std::size_t kReplyHeaderBytes = 9;
inline constexpr std::size_t kBlobChunkHeaderBytes = 9;
inline constexpr std::size_t kCommandHeaderBytes = 4;
inline constexpr std::size_t kSetSpotsHeaderBytes = 9;  // command header + first/total/count
inline constexpr std::size_t kSeedRecordBytes = 8;

// Reply payload sizes (offsets in these payloads are relative to the payload).
inline constexpr std::size_t kInfoReplyBytes = 42;
inline constexpr std::size_t kFetchBlobReplyBytes = 10;
inline constexpr std::size_t kSessionListHeaderBytes = 5;
inline constexpr std::size_t kSessionEntryBytes = 20;

// part_count is a u8.
inline constexpr std::size_t kMaxPartsPerFrame = 255;

// Commands must fit a full-speed report, whatever the link speed.
inline constexpr std::size_t kMaxCommandBytes = 64;

constexpr std::size_t spots_per_report(ReportSize size) noexcept {
    return (report_bytes(size) - kCentroidHeaderBytes) / kSpotRecordBytes;
}
constexpr std::size_t reply_payload_capacity(ReportSize size) noexcept {
    return report_bytes(size) - kReplyHeaderBytes;
}
constexpr std::size_t blob_data_capacity(ReportSize size) noexcept {
    return report_bytes(size) - kBlobChunkHeaderBytes;
}
constexpr std::size_t seeds_per_command(ReportSize size) noexcept {
    return (report_bytes(size) - kSetSpotsHeaderBytes) / kSeedRecordBytes;
}
constexpr std::size_t session_entries_per_reply(ReportSize size) noexcept {
    return (reply_payload_capacity(size) - kSessionListHeaderBytes) / kSessionEntryBytes;
}

// Fixed capacities of the in-memory structs: the high-speed maxima.
inline constexpr std::size_t kMaxSpotsPerReport = spots_per_report(ReportSize::kHighSpeed);
inline constexpr std::size_t kMaxReplyPayloadBytes = reply_payload_capacity(ReportSize::kHighSpeed);
inline constexpr std::size_t kMaxBlobChunkBytes = blob_data_capacity(ReportSize::kHighSpeed);
inline constexpr std::size_t kMaxSeedsPerCommand = seeds_per_command(ReportSize::kHighSpeed);
inline constexpr std::size_t kMaxSessionEntries = session_entries_per_reply(ReportSize::kHighSpeed);

// Reports needed for a frame of `spots` spots. An empty frame still takes one
// report (so the host sees its timestamp).
constexpr std::size_t reports_per_frame(std::size_t spots, ReportSize size) noexcept {
    const std::size_t cap = spots_per_report(size);
    return spots == 0 ? 1 : (spots + cap - 1) / cap;
}

// The largest frame one CentroidFrame sequence can carry (part_count is a
// u8, total_spots a u16).
constexpr std::size_t max_spots_per_frame(ReportSize size) noexcept {
    const std::size_t n = kMaxPartsPerFrame * spots_per_report(size);
    return n > 0xFFFF ? 0xFFFF : n;
}

constexpr bool frame_fits(std::size_t spots, ReportSize size) noexcept {
    return spots <= max_spots_per_frame(size);
}

// Frames are split canonically: every part but the last is full. Index of the
// first spot of part `part_index`, and the number of spots in that part.
constexpr std::size_t first_spot_of_part(std::size_t part_index, ReportSize size) noexcept {
    return part_index * spots_per_report(size);
}
constexpr std::size_t spots_in_part(std::size_t total_spots, std::size_t part_index,
                                    ReportSize size) noexcept {
    const std::size_t first = first_spot_of_part(part_index, size);
    if (first >= total_spots) return 0;
    const std::size_t left = total_spots - first;
    const std::size_t cap = spots_per_report(size);
    return left < cap ? left : cap;
}

// Polling intervals of interest (µs): full-speed interrupt endpoints poll at
// most every 1 ms; high-speed ones every 125 µs (bInterval 1). Debian 12's
// f_hid fixes bInterval: 10 ms at full speed, 1 ms at high speed.
inline constexpr std::uint32_t kFullSpeedMinIntervalUs = 1000;
inline constexpr std::uint32_t kHighSpeedMinIntervalUs = 125;
inline constexpr std::uint32_t kDebian12FullSpeedIntervalUs = 10000;
inline constexpr std::uint32_t kDebian12HighSpeedIntervalUs = 1000;

// Upper bound on the frame rate (Hz) for frames of `spots` spots when the host
// polls the IN endpoint every `interval_us` and receives one report per poll,
// all of them CentroidFrame reports. Status and Reply reports take slots too.
// Returns 0 if interval_us is 0 or the frame does not fit.
constexpr double max_frame_rate_hz(std::size_t spots, ReportSize size, std::uint32_t interval_us) noexcept {
    if (interval_us == 0 || !frame_fits(spots, size)) return 0.0;
    return 1e6 / (static_cast<double>(reports_per_frame(spots, size)) * static_cast<double>(interval_us));
}

static_assert(spots_per_report(ReportSize::kFullSpeed) == 2);
static_assert(spots_per_report(ReportSize::kHighSpeed) == 71);
static_assert(kSetSpotsHeaderBytes + seeds_per_command(ReportSize::kFullSpeed) * kSeedRecordBytes <=
              kMaxCommandBytes);
static_assert(kReplyHeaderBytes + kInfoReplyBytes <= 64, "get-info must answer in one full-speed report");
static_assert(kReplyHeaderBytes + kFetchBlobReplyBytes <= 64);
static_assert(session_entries_per_reply(ReportSize::kFullSpeed) >= 1);

}  // namespace emask::protocol::hid
