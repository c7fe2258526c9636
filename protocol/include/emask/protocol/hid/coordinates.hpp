// Spot coordinates on the wire (CentroidFrame spot records and set-spots
// seeds): Q13.10 fixed-point pixels in a signed 24-bit field.
#pragma once

#include <cstdint>

#include "emask/protocol/error.hpp"

namespace emask::protocol::hid {

// Quantum 1/1024 px, range [-8192, 8192) px. (0, 0) is the centre of the
// top-left pixel; x grows to the right, y downwards.
inline constexpr std::int32_t kCoordMinQ10 = -(1 << 23);
inline constexpr std::int32_t kCoordMaxQ10 = (1 << 23) - 1;
inline constexpr double kCoordQuantumPx = 1.0 / 1024.0;

// Pixels to the wire quantum, rounded to nearest (ties away from zero).
// Errors: kFieldOutOfRange (field `field`, offset 0) for NaN, infinities and
// values that round outside [kCoordMinQ10, kCoordMaxQ10].
Result<std::int32_t> px_to_q10(double px, const char* field = "coordinate");
constexpr double q10_to_px(std::int32_t q10) noexcept { return static_cast<double>(q10) * kCoordQuantumPx; }

}  // namespace emask::protocol::hid
