// Seed validation shared by check_seeds() and Tracker::set_seeds().
#pragma once

#include <cstddef>
#include <span>

#include "emask/tracker/tracker.hpp"

namespace emask::tracker::detail {

// Finite coordinates and unique ids (no frame bounds: set_seeds has no frame).
TrackerError check_seed_list(std::span<const Seed> seeds, std::size_t* bad_index) noexcept;

}  // namespace emask::tracker::detail
