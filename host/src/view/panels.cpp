#include "view/panels.hpp"

#include <cstdio>
#include <string>

#include <imgui.h>

#include "view/readouts.hpp"

namespace emask::host::view {

namespace {

constexpr float kCrossHalfPx = 7;
constexpr float kCrossThicknessPx = 2;
constexpr float kHoverRadiusPx = 8;

ImU32 to_imgui(const Rgba& c) { return IM_COL32(c.r, c.g, c.b, c.a); }

ImVec4 to_vec4(const Rgba& c) {
    return ImVec4(static_cast<float>(c.r) / 255.0F, static_cast<float>(c.g) / 255.0F,
                  static_cast<float>(c.b) / 255.0F, static_cast<float>(c.a) / 255.0F);
}

void state_row(const char* name, std::uint32_t count, const Rgba& colour) {
    ImGui::TableNextRow();
    ImGui::TableSetColumnIndex(0);
    ImGui::TextColored(to_vec4(colour), "+ %s", name);
    ImGui::TableSetColumnIndex(1);
    ImGui::Text("%u", count);
}

}  // namespace

void draw_camera_panel(const live::FeedSnapshot& snapshot, const Rect& panel, PanelState& state) {
    ImDrawList* draw = ImGui::GetBackgroundDrawList();
    const ImVec2 p0(panel.x_px, panel.y_px);
    const ImVec2 p1(panel.x_px + panel.width_px, panel.y_px + panel.height_px);
    draw->AddRectFilled(p0, p1, IM_COL32(18, 18, 22, 255));

    int cam_w = 0;
    int cam_h = 0;
    camera_extent(snapshot, cam_w, cam_h);
    const CameraMapping mapping = fit_camera(cam_w, cam_h, panel);
    const ImVec2 i0(mapping.offset_x_px, mapping.offset_y_px);
    const ImVec2 i1(mapping.offset_x_px + mapping.image_width_px,
                    mapping.offset_y_px + mapping.image_height_px);
    draw->AddRectFilled(i0, i1, IM_COL32(0, 0, 0, 255));
    draw->AddRect(i0, i1, IM_COL32(90, 90, 100, 255));
    char caption[64];
    std::snprintf(caption, sizeof caption, "camera %dx%d  frame %u", cam_w, cam_h, snapshot.frame_seq);
    draw->AddText(ImVec2(i0.x + 4, i0.y + 2), IM_COL32(150, 150, 160, 255), caption);

    layout_crosses(snapshot.spots, mapping, kCrossHalfPx, state.crosses);
    const ImVec2 mouse = ImGui::GetIO().MousePos;
    const int hovered = cross_under(state.crosses, mouse.x, mouse.y, kHoverRadiusPx);
    // Crosses are clipped to the camera image: a spot predicted outside the
    // frame must not paint over the other panels.
    draw->PushClipRect(i0, i1, true);
    for (std::size_t i = 0; i < state.crosses.size(); ++i) {
        const Cross& c = state.crosses[i];
        const ImU32 colour = to_imgui(c.colour);
        draw->AddLine(ImVec2(c.x_px - c.half_px, c.y_px), ImVec2(c.x_px + c.half_px + 1, c.y_px), colour,
                      kCrossThicknessPx);
        draw->AddLine(ImVec2(c.x_px, c.y_px - c.half_px), ImVec2(c.x_px, c.y_px + c.half_px + 1), colour,
                      kCrossThicknessPx);
        if (state.show_ids || static_cast<int>(i) == hovered) {
            const std::string id = std::to_string(c.id);
            draw->AddText(ImVec2(c.x_px + c.half_px + 2, c.y_px - c.half_px - 12), colour, id.c_str());
        }
    }
    draw->PopClipRect();
    if (hovered >= 0) {
        const Cross& c = state.crosses[static_cast<std::size_t>(hovered)];
        ImGui::SetTooltip("spot %u: %s", c.id, state_name(c.state));
    }
}

void draw_status_panel(const live::FeedSnapshot& snapshot, bool have_snapshot, live::LiveFeed& feed,
                       const Rect& panel, PanelState& state) {
    ImGui::SetNextWindowPos(ImVec2(panel.x_px, panel.y_px), ImGuiCond_Always);
    ImGui::SetNextWindowSize(ImVec2(panel.width_px, panel.height_px), ImGuiCond_Always);
    ImGui::Begin("status", nullptr,
                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                     ImGuiWindowFlags_NoSavedSettings);
    if (!have_snapshot) ImGui::TextUnformatted("waiting for the first frame...");
    const ImVec4 warn_colour(1.0F, 0.6F, 0.2F, 1.0F);
    if (ImGui::BeginTable("readouts", 2, ImGuiTableFlags_SizingFixedFit)) {
        for (const ReadoutLine& line : readout_lines(snapshot.stats)) {
            ImGui::TableNextRow();
            ImGui::TableSetColumnIndex(0);
            ImGui::TextUnformatted(line.label.c_str());
            ImGui::TableSetColumnIndex(1);
            if (line.warn) {
                ImGui::TextColored(warn_colour, "%s", line.value.c_str());
            } else {
                ImGui::TextUnformatted(line.value.c_str());
            }
        }
        ImGui::EndTable();
    }
    ImGui::Separator();
    const SpotCounts counts = count_states(snapshot.spots);
    if (ImGui::BeginTable("spots", 2, ImGuiTableFlags_SizingStretchProp | ImGuiTableFlags_RowBg)) {
        state_row("tracked", counts.tracked, state_colour(0));
        state_row("lost", counts.lost, state_colour(1));
        state_row("reacquired", counts.reacquired, state_colour(2));
        state_row("predicted", counts.predicted, state_colour(3));
        if (counts.other > 0) state_row("unknown", counts.other, state_colour(255));
        ImGui::EndTable();
    }
    ImGui::Text("spots %u  merged %u  near edge %u", counts.total(), counts.merged, counts.near_edge);
    ImGui::Separator();
    if (ImGui::Checkbox("record", &state.recording)) feed.set_recording(state.recording);
    ImGui::SameLine();
    ImGui::Checkbox("ids", &state.show_ids);
    ImGui::SameLine();
    state.reset_view = ImGui::Button("reset view");
    if (!feed.running()) {
        const std::string why = feed.error();
        ImGui::TextColored(why.empty() ? ImVec4(0.7F, 0.7F, 0.7F, 1) : warn_colour, "feed ended%s%s",
                           why.empty() ? "" : ": ", why.c_str());
    }
    ImGui::End();
}

}  // namespace emask::host::view
