// A square pixel window clipped to the frame.
#pragma once

#include <algorithm>
#include <cmath>

namespace emask::tracker::detail {

// The largest window radius the tracker supports, px. Fixed so that per-spot
// scratch (weights, edge samples) lives on the stack: no allocation per frame.
inline constexpr int kMaxWindowRadiusPx = 48;

struct Window {
    int x0 = 0, y0 = 0, x1 = -1, y1 = -1;  // inclusive bounds
    bool clipped = false;                  // some of the requested square lies outside the frame

    bool empty() const noexcept { return x1 < x0 || y1 < y0; }
    int width() const noexcept { return x1 - x0 + 1; }
    int height() const noexcept { return y1 - y0 + 1; }
};

// The square of half-size radius around (cx, cy), clipped to width x height.
inline Window clip_window(int cx, int cy, int radius, int width, int height) noexcept {
    Window w;
    w.x0 = std::max(cx - radius, 0);
    w.y0 = std::max(cy - radius, 0);
    w.x1 = std::min(cx + radius, width - 1);
    w.y1 = std::min(cy + radius, height - 1);
    w.clipped = w.x0 != cx - radius || w.y0 != cy - radius || w.x1 != cx + radius || w.y1 != cy + radius;
    return w;
}

// Nearest pixel index of a coordinate, saturated far outside the int range.
inline int nearest_pixel(double v) noexcept {
    if (!(v > -1e6)) return -1000000;  // also catches NaN
    if (v > 1e6) return 1000000;
    return static_cast<int>(std::floor(v + 0.5));
}

}  // namespace emask::tracker::detail
