// Local background under a spot: a plane fitted robustly to the ring of pixels
// just outside the centroid window.
#pragma once

#include "emask/tracker/image_view.hpp"

namespace emask::tracker::detail {

// b(x, y) = level + gx * (x - cx) + gy * (y - cy), DN.
struct PlaneBackground {
    double cx = 0, cy = 0;  // reference pixel (the ring's centre)
    double level = 0;       // DN at (cx, cy)
    double gx = 0, gy = 0;  // DN per px
    double noise = 0;       // robust RMS of the ring about the plane, DN (0 if not asked for)
    bool valid = false;     // false when fewer than two ring edges were inside the frame

    double at(double x, double y) const noexcept { return level + gx * (x - cx) + gy * (y - cy); }
};

// Fits the plane to the perimeter of the square of half-size ring_radius
// around pixel (cx, cy): the median of each of the four edges gives the level
// and the gradient, so a neighbouring spot or hot pixel on one edge does not
// pull it. Edges outside the frame are skipped (gradient 0 along that axis when
// either of its edges is missing). With want_noise, also the MAD-based noise.
template <typename Pixel>
PlaneBackground estimate_ring_background(const ImageView<Pixel>& image, int cx, int cy, int ring_radius,
                                         bool want_noise) noexcept;

}  // namespace emask::tracker::detail
