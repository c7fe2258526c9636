#include "view/crosses.hpp"

#include <algorithm>
#include <cmath>

namespace emask::host::view {

Rgba state_colour(std::uint8_t state) noexcept {
    switch (state) {
        case 0: return {0, 230, 0, 255};     // tracked
        case 1: return {235, 40, 40, 255};   // lost
        case 2: return {245, 205, 0, 255};   // reacquired
        case 3: return {60, 150, 255, 255};  // predicted
        default: return {160, 160, 160, 255};
    }
}

const char* state_name(std::uint8_t state) noexcept {
    switch (state) {
        case 0: return "tracked";
        case 1: return "lost";
        case 2: return "reacquired";
        case 3: return "predicted";
        default: return "unknown";
    }
}

void camera_extent(const live::FeedSnapshot& snapshot, int& width_px, int& height_px) noexcept {
    if (snapshot.camera_width_px > 0 && snapshot.camera_height_px > 0) {
        width_px = snapshot.camera_width_px;
        height_px = snapshot.camera_height_px;
        return;
    }
    float max_x = 639;
    float max_y = 479;
    for (const live::SpotView& s : snapshot.spots) {
        if (std::isfinite(s.x_px) && s.x_px < 1e6F) max_x = std::max(max_x, s.x_px);
        if (std::isfinite(s.y_px) && s.y_px < 1e6F) max_y = std::max(max_y, s.y_px);
    }
    width_px = static_cast<int>(std::ceil(max_x)) + 1;
    height_px = static_cast<int>(std::ceil(max_y)) + 1;
}

CameraMapping fit_camera(int camera_width_px, int camera_height_px, const Rect& panel,
                         float margin_px) noexcept {
    const auto cw = static_cast<float>(std::max(1, camera_width_px));
    const auto ch = static_cast<float>(std::max(1, camera_height_px));
    const float margin = std::isfinite(margin_px) ? std::max(0.0F, margin_px) : 0.0F;
    const float avail_w = std::max(1.0F, panel.width_px - 2 * margin);
    const float avail_h = std::max(1.0F, panel.height_px - 2 * margin);
    CameraMapping m;
    m.scale = std::min(avail_w / cw, avail_h / ch);
    m.image_width_px = cw * m.scale;
    m.image_height_px = ch * m.scale;
    m.offset_x_px = panel.x_px + (panel.width_px - m.image_width_px) / 2;
    m.offset_y_px = panel.y_px + (panel.height_px - m.image_height_px) / 2;
    return m;
}

void layout_crosses(std::span<const live::SpotView> spots, const CameraMapping& mapping, float half_px,
                    std::vector<Cross>& out) {
    out.clear();
    for (const live::SpotView& s : spots) {
        if (!std::isfinite(s.x_px) || !std::isfinite(s.y_px)) continue;
        Cross c;
        c.x_px = mapping.to_panel_x(s.x_px);
        c.y_px = mapping.to_panel_y(s.y_px);
        c.half_px = half_px;
        c.colour = state_colour(s.state);
        c.id = s.id;
        c.state = s.state;
        out.push_back(c);
    }
}

int cross_under(std::span<const Cross> crosses, float x_px, float y_px, float radius_px) noexcept {
    int best = -1;
    float best_d2 = radius_px * radius_px;
    for (std::size_t i = 0; i < crosses.size(); ++i) {
        const float dx = crosses[i].x_px - x_px;
        const float dy = crosses[i].y_px - y_px;
        const float d2 = dx * dx + dy * dy;
        if (d2 <= best_d2) {
            best_d2 = d2;
            best = static_cast<int>(i);
        }
    }
    return best;
}

SpotCounts count_states(std::span<const live::SpotView> spots) noexcept {
    SpotCounts c;
    for (const live::SpotView& s : spots) {
        switch (s.state) {
            case 0: ++c.tracked; break;
            case 1: ++c.lost; break;
            case 2: ++c.reacquired; break;
            case 3: ++c.predicted; break;
            default: ++c.other; break;
        }
        if (s.merged) ++c.merged;
        if (s.near_edge) ++c.near_edge;
    }
    return c;
}

}  // namespace emask::host::view
