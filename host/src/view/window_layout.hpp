// Where each part of the viewer goes in a window of a given size: the head
// on the left, the camera panel (tracking crosses) top right, the readouts
// below it. Pure, so that a screenshot test can compute where a cross must be
// drawn from the same numbers the viewer used.
#pragma once

namespace emask::host::view {

struct Rect {
    float x_px = 0;  // top-left corner, window pixels (x right, y down)
    float y_px = 0;
    float width_px = 0;
    float height_px = 0;
};

struct WindowLayout {
    Rect head;          // the 3-D head's viewport
    Rect camera_panel;  // the camera image's frame, crosses inside it
    Rect status_panel;  // readouts, spot table, controls
};

// The right column is 38 % of the width, clamped to [240, 560] px (and never
// more than the window); the camera panel is its width × 3/4, at most half
// the height; the status panel takes the rest of the column. Sizes below
// 1 px are treated as 1.
WindowLayout layout_window(int width_px, int height_px) noexcept;

}  // namespace emask::host::view
