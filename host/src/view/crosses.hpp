// The camera panel's content: tracked spots as crosses at their camera-space
// positions, coloured by state (docs/protocol.md §1.4), and the counts the
// spot table shows. Pure geometry and colours; the window draws them.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "live/live_feed.hpp"
#include "view/window_layout.hpp"

namespace emask::host::view {

struct Rgba {
    std::uint8_t r = 0, g = 0, b = 0, a = 255;
    bool operator==(const Rgba&) const = default;
};

// tracked green, lost red, reacquired yellow, predicted blue; any other
// state value grey (a newer device's state this host does not know).
Rgba state_colour(std::uint8_t state) noexcept;
// "tracked", "lost", "reacquired", "predicted", or "unknown".
const char* state_name(std::uint8_t state) noexcept;

// Camera pixels → panel pixels: a uniform scale, the camera image centred in
// the panel (letterboxed). Pixel centres: camera (0, 0) is the centre of the
// top-left pixel, so it maps to offset + 0.5 × scale.
struct CameraMapping {
    float scale = 1;  // panel px per camera px
    float offset_x_px = 0;
    float offset_y_px = 0;
    float image_width_px = 0;  // the camera image's extent in the panel
    float image_height_px = 0;
    float to_panel_x(float x_px) const noexcept { return offset_x_px + (x_px + 0.5F) * scale; }
    float to_panel_y(float y_px) const noexcept { return offset_y_px + (y_px + 0.5F) * scale; }
};

// The camera frame's size to draw: the feed's when it gives one (> 0), else
// at least 640 × 480 grown to hold every spot (a replay knows no camera).
void camera_extent(const live::FeedSnapshot& snapshot, int& width_px, int& height_px) noexcept;

// Fits a camera_width × camera_height image into `panel` with `margin_px` on
// every side. Non-positive sizes count as 1.
CameraMapping fit_camera(int camera_width_px, int camera_height_px, const Rect& panel,
                         float margin_px = 6) noexcept;

struct Cross {
    float x_px = 0;  // centre, window pixels
    float y_px = 0;
    float half_px = 0;  // arm length
    Rgba colour;
    std::uint32_t id = 0;
    std::uint8_t state = 0;
};

// One cross per spot with finite coordinates, in the snapshot's order.
void layout_crosses(std::span<const live::SpotView> spots, const CameraMapping& mapping, float half_px,
                    std::vector<Cross>& out);

// The spot nearest (x, y) within radius_px, or -1: what the mouse hovers.
int cross_under(std::span<const Cross> crosses, float x_px, float y_px, float radius_px) noexcept;

struct SpotCounts {
    std::uint32_t tracked = 0;
    std::uint32_t lost = 0;
    std::uint32_t reacquired = 0;
    std::uint32_t predicted = 0;
    std::uint32_t other = 0;   // an unknown state value
    std::uint32_t merged = 0;  // flags, counted besides the state
    std::uint32_t near_edge = 0;
    std::uint32_t total() const noexcept { return tracked + lost + reacquired + predicted + other; }
};

SpotCounts count_states(std::span<const live::SpotView> spots) noexcept;

}  // namespace emask::host::view
