#include "emask/protocol/hid/centroid_frame.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include "wire.hpp"

namespace emask::protocol::hid {
namespace {

using detail::get;
using detail::put;

// Header offsets (docs/protocol.md §1.4).
constexpr std::size_t kPartIndex = 1;
constexpr std::size_t kPartCount = 2;
constexpr std::size_t kSpotCount = 3;
constexpr std::size_t kFrameSeq = 4;
constexpr std::size_t kTimestamp = 8;
constexpr std::size_t kExposure = 16;
constexpr std::size_t kWidth = 20;
constexpr std::size_t kHeight = 22;
constexpr std::size_t kTotalSpots = 24;
static_assert(kTotalSpots + 2 == kCentroidHeaderBytes);

// Spot record offsets, relative to the record.
constexpr std::size_t kSpotId = 0;
constexpr std::size_t kSpotFlags = 2;
constexpr std::size_t kSpotQuality = 3;
constexpr std::size_t kSpotX = 4;
constexpr std::size_t kSpotY = 7;
constexpr std::size_t kSpotIntensity = 10;
static_assert(kSpotIntensity + 4 == kSpotRecordBytes);

constexpr std::uint8_t kStateMask = 0x03;
constexpr std::uint8_t kMergedBit = 0x04;
constexpr std::uint8_t kNearEdgeBit = 0x08;
constexpr std::uint8_t kReservedFlags = 0xF0;

constexpr std::size_t spot_offset(std::size_t i) noexcept {
    return kCentroidHeaderBytes + i * kSpotRecordBytes;
}

// The part bookkeeping rules shared by decoder and encoder.
std::optional<DecodeError> check_parts(const CentroidFrame& f, ReportSize size) noexcept {
    if (f.part_count == 0) return fail(ErrorCode::kFieldOutOfRange, "CentroidFrame.part_count", kPartCount);
    if (f.part_index >= f.part_count) {
        return fail(ErrorCode::kInconsistent, "CentroidFrame.part_index", kPartIndex);
    }
    if (f.spot_count > spots_per_report(size)) {
        return fail(ErrorCode::kInconsistent, "CentroidFrame.spot_count", kSpotCount);
    }
    if (f.part_count != reports_per_frame(f.total_spots, size)) {
        return fail(ErrorCode::kInconsistent, "CentroidFrame.part_count", kPartCount);
    }
    if (f.spot_count != spots_in_part(f.total_spots, f.part_index, size)) {
        return fail(ErrorCode::kInconsistent, "CentroidFrame.spot_count", kSpotCount);
    }
    return std::nullopt;
}

}  // namespace

Result<std::uint8_t> rms_radius_px_to_q4(double rms_radius_px) {
    if (std::isnan(rms_radius_px) || rms_radius_px < 0.0) {
        return fail(ErrorCode::kFieldOutOfRange, "SpotRecord.rms_radius", 0);
    }
    const double q = std::round(rms_radius_px * 16.0);
    return static_cast<std::uint8_t>(std::min(q, 255.0));
}

const char* to_string(SpotState state) noexcept {
    switch (state) {
        case SpotState::kTracked: return "tracked";
        case SpotState::kLost: return "lost";
        case SpotState::kReacquired: return "reacquired";
        case SpotState::kPredicted: return "predicted";
    }
    return "unknown";
}

bool operator==(const CentroidFrame& a, const CentroidFrame& b) noexcept {
    return a.frame == b.frame && a.part_index == b.part_index && a.part_count == b.part_count &&
           a.total_spots == b.total_spots && a.spot_count == b.spot_count &&
           std::equal(a.spots.begin(), a.spots.begin() + a.spot_count, b.spots.begin());
}

Result<CentroidFrame> decode_centroid_frame(ByteSpan report) {
    const auto size =
        detail::check_report(report, ReportId::kCentroidFrame, "CentroidFrame", "CentroidFrame.report_id");
    if (!size) return size.error();

    CentroidFrame f;
    f.part_index = report[kPartIndex];
    f.part_count = report[kPartCount];
    f.spot_count = report[kSpotCount];
    f.frame.frame_seq = get<std::uint32_t>(report, kFrameSeq);
    f.frame.timestamp_us = get<std::uint64_t>(report, kTimestamp);
    f.frame.exposure_us = get<std::uint32_t>(report, kExposure);
    f.frame.width_px = get<std::uint16_t>(report, kWidth);
    f.frame.height_px = get<std::uint16_t>(report, kHeight);
    f.total_spots = get<std::uint16_t>(report, kTotalSpots);
    if (auto e = check_parts(f, *size)) return *e;

    // spot_count <= spots_per_report(size), so every record is inside the report.
    for (std::size_t i = 0; i < f.spot_count; ++i) {
        const std::size_t at = spot_offset(i);
        const ByteSpan rec = report.subspan(at, kSpotRecordBytes);
        const std::uint8_t flags = rec[kSpotFlags];
        if (flags & kReservedFlags) return fail(ErrorCode::kBadMagic, "SpotRecord.flags", at + kSpotFlags);
        SpotRecord& s = f.spots[i];
        s.id = get<std::uint16_t>(rec, kSpotId);
        s.state = static_cast<SpotState>(flags & kStateMask);
        s.merged = (flags & kMergedBit) != 0;
        s.near_edge = (flags & kNearEdgeBit) != 0;
        s.rms_radius_q4_px = rec[kSpotQuality];
        s.x_q10_px = detail::get_i24(rec, kSpotX);
        s.y_q10_px = detail::get_i24(rec, kSpotY);
        s.intensity_dn = get<std::uint32_t>(rec, kSpotIntensity);
    }

    const std::size_t pad = detail::first_nonzero(report, spot_offset(f.spot_count));
    if (pad != report.size()) return fail(ErrorCode::kBadMagic, "CentroidFrame.padding", pad);
    return f;
}

Result<std::size_t> encode(const CentroidFrame& f, MutableByteSpan report) {
    const auto size = detail::begin_report(report, ReportId::kCentroidFrame, "CentroidFrame");
    if (!size) return size.error();
    if (auto e = check_parts(f, *size)) return *e;

    report[kPartIndex] = f.part_index;
    report[kPartCount] = f.part_count;
    report[kSpotCount] = f.spot_count;
    put<std::uint32_t>(report, kFrameSeq, f.frame.frame_seq);
    put<std::uint64_t>(report, kTimestamp, f.frame.timestamp_us);
    put<std::uint32_t>(report, kExposure, f.frame.exposure_us);
    put<std::uint16_t>(report, kWidth, f.frame.width_px);
    put<std::uint16_t>(report, kHeight, f.frame.height_px);
    put<std::uint16_t>(report, kTotalSpots, f.total_spots);

    for (std::size_t i = 0; i < f.spot_count; ++i) {
        const std::size_t at = spot_offset(i);
        const SpotRecord& s = f.spots[i];
        const auto state = static_cast<std::uint8_t>(s.state);
        if (state > kStateMask) return fail(ErrorCode::kFieldOutOfRange, "SpotRecord.state", at + kSpotFlags);
        if (!detail::fits_i24(s.x_q10_px))
            return fail(ErrorCode::kFieldOutOfRange, "SpotRecord.x", at + kSpotX);
        if (!detail::fits_i24(s.y_q10_px))
            return fail(ErrorCode::kFieldOutOfRange, "SpotRecord.y", at + kSpotY);
        const MutableByteSpan rec = report.subspan(at, kSpotRecordBytes);
        put<std::uint16_t>(rec, kSpotId, s.id);
        rec[kSpotFlags] =
            static_cast<std::uint8_t>(state | (s.merged ? kMergedBit : 0) | (s.near_edge ? kNearEdgeBit : 0));
        rec[kSpotQuality] = s.rms_radius_q4_px;
        detail::put_i24(rec, kSpotX, s.x_q10_px);
        detail::put_i24(rec, kSpotY, s.y_q10_px);
        put<std::uint32_t>(rec, kSpotIntensity, s.intensity_dn);
    }
    return report.size();
}

Result<CentroidFrame> make_frame_part(const FrameHeader& frame, std::span<const SpotRecord> spots,
                                      std::size_t part_index, ReportSize size) {
    if (!frame_fits(spots.size(), size)) {
        return fail(ErrorCode::kFieldOutOfRange, "CentroidFrame.total_spots", kTotalSpots);
    }
    const std::size_t parts = reports_per_frame(spots.size(), size);
    if (part_index >= parts) return fail(ErrorCode::kInconsistent, "CentroidFrame.part_index", kPartIndex);

    CentroidFrame f;
    f.frame = frame;
    f.part_index = static_cast<std::uint8_t>(part_index);
    f.part_count = static_cast<std::uint8_t>(parts);
    f.total_spots = static_cast<std::uint16_t>(spots.size());
    const std::size_t first = first_spot_of_part(part_index, size);
    const std::size_t n = spots_in_part(spots.size(), part_index, size);
    f.spot_count = static_cast<std::uint8_t>(n);
    std::copy_n(spots.begin() + static_cast<std::ptrdiff_t>(first), n, f.spots.begin());
    return f;
}

}  // namespace emask::protocol::hid
