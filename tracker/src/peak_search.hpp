// Coarse acquisition: the brightest 3x3 neighbourhood near a point. A single
// hot pixel scores one ninth of its value, so a real spot wins over it.
#pragma once

#include <span>

#include "emask/tracker/image_view.hpp"

namespace emask::tracker::detail {

struct Point {
    double x_px = 0;
    double y_px = 0;
};

struct Peak {
    bool found = false;
    int x = 0, y = 0;      // pixel of the brightest 3x3 sum
    double sum3x3_dn = 0;  // that sum, DN
};

// Searches the disc of the given radius around (cx, cy), skipping pixels
// closer than exclusion_px to any of the excluded points (spots already
// claimed by other ids). Never reads outside the frame.
template <typename Pixel>
Peak find_peak(const ImageView<Pixel>& image, double cx, double cy, double radius_px,
               std::span<const Point> excluded, double exclusion_px) noexcept;

}  // namespace emask::tracker::detail

namespace emask::tracker::detail {

// Hill-climbs the 3x3 sums from (x, y) to the nearest local maximum (at most
// max_steps moves): the spot an operator clicked "on or near", rather than a
// brighter neighbour. found = false on an empty frame or a frame under 3x3.
template <typename Pixel>
Peak climb_to_peak(const ImageView<Pixel>& image, double x, double y, int max_steps) noexcept;

}  // namespace emask::tracker::detail
