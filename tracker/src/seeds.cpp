#include <bitset>
#include <cmath>
#include <limits>

#include "emask/tracker/tracker.hpp"
#include "seeds.hpp"

namespace emask::tracker {

namespace {

// Ids are 16-bit: one bit each marks the ids seen so far (8 KiB of stack;
// seeds are checked once, not per frame).
TrackerError check_ids_and_coordinates(std::span<const Seed> seeds, int width, int height,
                                       std::size_t* bad_index) noexcept {
    std::bitset<std::numeric_limits<std::uint16_t>::max() + 1> seen;
    const bool bounded = width > 0 && height > 0;
    for (std::size_t i = 0; i < seeds.size(); ++i) {
        const Seed& s = seeds[i];
        bool bad = !std::isfinite(s.x_px) || !std::isfinite(s.y_px);
        if (!bad && bounded)
            bad = s.x_px < -0.5 || s.y_px < -0.5 || s.x_px >= width - 0.5 || s.y_px >= height - 0.5;
        if (bad) {
            if (bad_index) *bad_index = i;
            return TrackerError::kBadCoordinate;
        }
        if (seen.test(s.id)) {
            if (bad_index) *bad_index = i;
            return TrackerError::kDuplicateId;
        }
        seen.set(s.id);
    }
    return TrackerError::kNone;
}

}  // namespace

TrackerError check_seeds(std::span<const Seed> seeds, int width, int height,
                         std::size_t* bad_index) noexcept {
    return check_ids_and_coordinates(seeds, width, height, bad_index);
}

namespace detail {
TrackerError check_seed_list(std::span<const Seed> seeds, std::size_t* bad_index) noexcept {
    return check_ids_and_coordinates(seeds, 0, 0, bad_index);
}
}  // namespace detail

}  // namespace emask::tracker
