// The ImGui parts of the window, drawn each frame from the current snapshot:
// the camera panel (crosses on the background draw list, at the pixels
// window_layout + crosses say) and the status panel (readouts, spot table,
// controls).
#pragma once

#include <vector>

#include "live/live_feed.hpp"
#include "view/crosses.hpp"
#include "view/window_layout.hpp"

namespace emask::host::view {

struct PanelState {
    bool show_ids = false;
    bool recording = false;
    bool reset_view = false;     // set by the button for one frame
    std::vector<Cross> crosses;  // reused between frames
};

// Background, the camera frame and one cross per spot (ids when show_ids or
// under the mouse).
void draw_camera_panel(const live::FeedSnapshot& snapshot, const Rect& panel, PanelState& state);

// Readouts, the spot-state table, record / ids / reset controls and, once the
// feed ended, why. Calls feed.set_recording when the toggle changes.
void draw_status_panel(const live::FeedSnapshot& snapshot, bool have_snapshot, live::LiveFeed& feed,
                       const Rect& panel, PanelState& state);

}  // namespace emask::host::view
