// CentroidFrame (Report ID 0x01, input): the tracked spots of one camera
// frame. A frame's spots may span several reports ("parts"); every part
// repeats the frame header so each report is self-describing, and the host
// detects a missing part from part_index/part_count/total_spots.
// Layout: docs/protocol.md §1.4.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "emask/protocol/bytes.hpp"
#include "emask/protocol/error.hpp"
#include "emask/protocol/hid/capacity.hpp"
#include "emask/protocol/hid/coordinates.hpp"
#include "emask/protocol/hid/report.hpp"

namespace emask::protocol::hid {

// The quality byte of a spot is its RMS radius (second-moment radius,
// sqrt((Ixx + Iyy) / I)) in 1/16 px, saturating at 255 (>= 15.94 px).
// Errors: kFieldOutOfRange ("SpotRecord.rms_radius") for NaN or negative input.
Result<std::uint8_t> rms_radius_px_to_q4(double rms_radius_px);
constexpr double q4_to_rms_radius_px(std::uint8_t q4) noexcept { return static_cast<double>(q4) / 16.0; }

enum class SpotState : std::uint8_t {
    kTracked = 0,     // measured in this frame, continuing a track
    kLost = 1,        // not found in this frame; position is the last estimate
    kReacquired = 2,  // found again after being lost
    kPredicted = 3,   // not measured (e.g. occluded); position is the prediction
};

const char* to_string(SpotState state) noexcept;

struct SpotRecord {
    std::uint16_t id = 0;
    SpotState state = SpotState::kTracked;
    bool merged = false;                // flags bit 2: blob merged with a neighbour's
    bool near_edge = false;             // flags bit 3: within the search radius of the image border
    std::uint8_t rms_radius_q4_px = 0;  // quality: RMS radius, 1/16 px, saturating at 255
    std::int32_t x_q10_px = 0;          // 1/1024 px, [kCoordMinQ10, kCoordMaxQ10]
    std::int32_t y_q10_px = 0;          // 1/1024 px, [kCoordMinQ10, kCoordMaxQ10]
    std::uint32_t intensity_dn = 0;     // integrated intensity above background, DN

    friend bool operator==(const SpotRecord&, const SpotRecord&) = default;
};

// The per-frame fields every part repeats.
struct FrameHeader {
    std::uint32_t frame_seq = 0;     // camera frame sequence number (wraps)
    std::uint64_t timestamp_us = 0;  // mid-exposure, device CLOCK_MONOTONIC, µs
    std::uint32_t exposure_us = 0;   // exposure time, µs
    std::uint16_t width_px = 0;      // image width, px
    std::uint16_t height_px = 0;     // image height, px

    friend bool operator==(const FrameHeader&, const FrameHeader&) = default;
};

struct CentroidFrame {
    FrameHeader frame;
    std::uint8_t part_index = 0;                         // < part_count
    std::uint8_t part_count = 1;                         // == reports_per_frame(total_spots, size)
    std::uint16_t total_spots = 0;                       // spots in the whole frame
    std::uint8_t spot_count = 0;                         // == spots_in_part(total_spots, part_index, size)
    std::array<SpotRecord, kMaxSpotsPerReport> spots{};  // first spot_count are used

    std::span<const SpotRecord> used_spots() const noexcept { return {spots.data(), spot_count}; }
};

// Compares the header and the first spot_count spots (the rest is unused).
bool operator==(const CentroidFrame& a, const CentroidFrame& b) noexcept;

// Errors (field names "CentroidFrame.*" / "SpotRecord.*", offsets into the report):
//   kWrongLength     report is not exactly 64 or 1024 bytes
//   kUnknownReport   byte 0 is not 0x01
//   kFieldOutOfRange part_count == 0
//   kInconsistent    part_index >= part_count; spot_count > spots_per_report;
//                    part_count or spot_count disagree with the canonical split
//                    of total_spots
//   kBadMagic        reserved flag bits or padding not zero
Result<CentroidFrame> decode_centroid_frame(ByteSpan report);

// Writes exactly report.size() bytes (which must be 64 or 1024) and returns
// that size. Errors: kWrongLength for any other buffer size; the decoder's
// kFieldOutOfRange/kInconsistent cases; kFieldOutOfRange for a state outside
// the enum or x/y outside the 24-bit range. On error the buffer content is
// unspecified.
Result<std::size_t> encode(const CentroidFrame& frame, MutableByteSpan report);

// Part `part_index` of the canonical split of a frame whose spots are `spots`.
// Errors: kFieldOutOfRange ("CentroidFrame.total_spots") if the frame does not
// fit max_spots_per_frame(size); kInconsistent ("CentroidFrame.part_index")
// if part_index >= reports_per_frame(spots.size(), size).
Result<CentroidFrame> make_frame_part(const FrameHeader& frame, std::span<const SpotRecord> spots,
                                      std::size_t part_index, ReportSize size);

}  // namespace emask::protocol::hid
