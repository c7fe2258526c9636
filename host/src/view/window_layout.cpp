#include "view/window_layout.hpp"

#include <algorithm>

namespace emask::host::view {

WindowLayout layout_window(int width_px, int height_px) noexcept {
    const auto w = static_cast<float>(std::max(1, width_px));
    const auto h = static_cast<float>(std::max(1, height_px));
    const float column = std::min(w, std::clamp(0.38F * w, 240.0F, 560.0F));
    const float camera_h = std::min(column * 0.75F, h * 0.5F);
    WindowLayout l;
    l.head = {0, 0, w - column, h};
    l.camera_panel = {w - column, 0, column, camera_h};
    l.status_panel = {w - column, camera_h, column, h - camera_h};
    return l;
}

}  // namespace emask::host::view
