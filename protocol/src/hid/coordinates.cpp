#include "emask/protocol/hid/coordinates.hpp"

#include <cmath>

namespace emask::protocol::hid {

Result<std::int32_t> px_to_q10(double px, const char* field) {
    if (!std::isfinite(px)) return fail(ErrorCode::kFieldOutOfRange, field, 0);
    const double q = std::round(px * 1024.0);
    if (q < static_cast<double>(kCoordMinQ10) || q > static_cast<double>(kCoordMaxQ10)) {
        return fail(ErrorCode::kFieldOutOfRange, field, 0);
    }
    return static_cast<std::int32_t>(q);
}

}  // namespace emask::protocol::hid
