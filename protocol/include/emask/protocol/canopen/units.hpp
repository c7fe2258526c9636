// Turntable angle units. The drive's position unit is the encoder count of the
// turntable (load side): counts_per_turn counts make one full turn of the
// table, configured per board (default 2^20). Velocities are counts/s with the
// same factor. i32 positions cover +-2047 turns at 2^20 counts per turn.
#pragma once

#include <cstdint>

#include "emask/protocol/error.hpp"

namespace emask::protocol::canopen {

inline constexpr std::uint32_t kDefaultCountsPerTurn = 1U << 20;

// counts * 360 / counts_per_turn.
// Errors: kFieldOutOfRange "counts_per_turn" (0).
Result<double> counts_to_deg(std::int64_t counts, std::uint32_t counts_per_turn) noexcept;

// deg * counts_per_turn / 360, rounded to the nearest count (ties away from 0).
// Errors: kFieldOutOfRange "counts_per_turn" (0); kFieldOutOfRange "deg" (not
// finite, or the result does not fit an i32).
Result<std::int32_t> deg_to_counts(double deg, std::uint32_t counts_per_turn) noexcept;

// Same conversions for velocities (counts/s <-> deg/s).
inline Result<double> counts_per_s_to_deg_per_s(std::int64_t counts_per_s,
                                                std::uint32_t counts_per_turn) noexcept {
    return counts_to_deg(counts_per_s, counts_per_turn);
}
inline Result<std::int32_t> deg_per_s_to_counts_per_s(double deg_per_s,
                                                      std::uint32_t counts_per_turn) noexcept {
    return deg_to_counts(deg_per_s, counts_per_turn);
}

}  // namespace emask::protocol::canopen
