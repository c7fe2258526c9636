#include "emask/protocol/canopen/units.hpp"

#include <cmath>
#include <limits>

namespace emask::protocol::canopen {

Result<double> counts_to_deg(std::int64_t counts, std::uint32_t counts_per_turn) noexcept {
    if (counts_per_turn == 0) return fail(ErrorCode::kFieldOutOfRange, "counts_per_turn", 0);
    return static_cast<double>(counts) * 360.0 / static_cast<double>(counts_per_turn);
}

Result<std::int32_t> deg_to_counts(double deg, std::uint32_t counts_per_turn) noexcept {
    if (counts_per_turn == 0) return fail(ErrorCode::kFieldOutOfRange, "counts_per_turn", 0);
    if (!std::isfinite(deg)) return fail(ErrorCode::kFieldOutOfRange, "deg", 0);
    const double counts = std::round(deg * static_cast<double>(counts_per_turn) / 360.0);
    if (counts < static_cast<double>(std::numeric_limits<std::int32_t>::min()) ||
        counts > static_cast<double>(std::numeric_limits<std::int32_t>::max())) {
        return fail(ErrorCode::kFieldOutOfRange, "deg", 0);
    }
    return static_cast<std::int32_t>(counts);
}

}  // namespace emask::protocol::canopen
