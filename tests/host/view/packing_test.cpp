// Snapshot → GPU buffers, the window layout, crosses and readout text.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "view/crosses.hpp"
#include "view/framebuffer_image.hpp"
#include "view/mesh_packing.hpp"
#include "view/readouts.hpp"
#include "view/window_layout.hpp"

namespace emask::host::view {
namespace {

TEST(MeshPacking, InterleavesPositionNormalUvAndSanitises) {
    model::Mesh m;
    m.position_mm = {{1, 2, 3}, {4, std::numeric_limits<float>::quiet_NaN(), 6}, {7, 8, 9}};
    m.normal = {{0, 1, 0}, {1, 0, 0}};  // the third has none
    m.uv = {{0.25F, 0.5F}, {0.75F, 1.0F}, {0.1F, 0.2F}};
    std::vector<float> v;
    ASSERT_EQ(pack_vertices(m, v), 3U);
    ASSERT_EQ(v.size(), 3 * kFloatsPerVertex);
    EXPECT_FLOAT_EQ(v[0], 1);
    EXPECT_FLOAT_EQ(v[2], 3);
    EXPECT_FLOAT_EQ(v[kNormalOffsetFloats + 1], 1);
    EXPECT_FLOAT_EQ(v[kUvOffsetFloats], 0.25F);
    EXPECT_FLOAT_EQ(v[kUvOffsetFloats + 1], 0.5F);
    EXPECT_FLOAT_EQ(v[kFloatsPerVertex + 1], 0);  // NaN → 0
    EXPECT_FLOAT_EQ(v[kFloatsPerVertex + kUvOffsetFloats], 0.75F);
    EXPECT_FLOAT_EQ(v[2 * kFloatsPerVertex + kNormalOffsetFloats + 2], 1);  // missing normal → +Z
    EXPECT_FLOAT_EQ(v[2 * kFloatsPerVertex + kUvOffsetFloats + 1], 0.2F);
    // Reuse: same size, no reallocation.
    const float* before = v.data();
    m.position_mm[0] = {10, 20, 30};
    pack_vertices(m, v);
    EXPECT_EQ(v.data(), before);
    EXPECT_FLOAT_EQ(v[0], 10);
}

TEST(MeshPacking, DropsTrianglesWithOutOfRangeIndices) {
    model::Mesh m;
    m.position_mm.resize(4);
    m.triangles = {{0, 1, 2}, {1, 2, 4}, {-1, 0, 1}, {3, 2, 1}};
    std::vector<std::uint32_t> idx;
    ASSERT_EQ(pack_triangles(m, idx), 2U);
    ASSERT_EQ(idx.size(), 6U);
    EXPECT_EQ(idx[0], 0U);
    EXPECT_EQ(idx[2], 2U);
    EXPECT_EQ(idx[3], 3U);
    EXPECT_EQ(idx[5], 1U);
}

TEST(WindowLayout, ColumnsTileTheWindow) {
    const WindowLayout l = layout_window(1280, 800);
    EXPECT_FLOAT_EQ(l.head.x_px, 0);
    EXPECT_FLOAT_EQ(l.head.width_px + l.camera_panel.width_px, 1280);
    EXPECT_NEAR(l.camera_panel.width_px, 0.38 * 1280, 1e-3);
    EXPECT_FLOAT_EQ(l.camera_panel.height_px, l.camera_panel.width_px * 0.75F);
    EXPECT_FLOAT_EQ(l.status_panel.y_px, l.camera_panel.height_px);
    EXPECT_FLOAT_EQ(l.status_panel.y_px + l.status_panel.height_px, 800);
    // Narrow and short windows: the column's lower bound, the camera's half height.
    const WindowLayout small = layout_window(400, 300);
    EXPECT_FLOAT_EQ(small.camera_panel.width_px, 240);
    EXPECT_FLOAT_EQ(small.camera_panel.height_px, 150);
    const WindowLayout wide = layout_window(4000, 2000);
    EXPECT_FLOAT_EQ(wide.camera_panel.width_px, 560);
    const WindowLayout tiny = layout_window(-5, 0);
    EXPECT_GE(tiny.head.width_px, 0);
    EXPECT_LE(tiny.camera_panel.width_px, 1);
}

TEST(Crosses, CameraFitsTheFrameCentredWithItsAspect) {
    const Rect panel{100, 10, 412, 400};
    const CameraMapping m = fit_camera(640, 480, panel, 6);
    EXPECT_FLOAT_EQ(m.scale, 400.0F / 640.0F);  // the width limits: 400 / 640 < 388 / 480
    EXPECT_FLOAT_EQ(m.image_width_px, 400);
    EXPECT_FLOAT_EQ(m.image_height_px, 300);
    EXPECT_FLOAT_EQ(m.offset_x_px, 106);
    EXPECT_FLOAT_EQ(m.offset_y_px, 10 + (400 - 300) / 2.0F);  // centred: letterboxed
    EXPECT_FLOAT_EQ(m.to_panel_x(0), 106 + 0.5F * m.scale);   // pixel centre
    EXPECT_FLOAT_EQ(m.to_panel_y(479), 60 + 479.5F * m.scale);
    // The height limits: 388 / 1000 < 400 / 100.
    const CameraMapping tall = fit_camera(100, 1000, panel, 6);
    EXPECT_FLOAT_EQ(tall.scale, 388.0F / 1000.0F);
    EXPECT_FLOAT_EQ(tall.offset_y_px, 16);
    EXPECT_FLOAT_EQ(tall.offset_x_px, 100 + (412 - 38.8F) / 2);
}

TEST(Crosses, ColoursNamesAndLayoutByState) {
    EXPECT_EQ(state_colour(0), (Rgba{0, 230, 0, 255}));
    EXPECT_EQ(state_colour(1), (Rgba{235, 40, 40, 255}));
    EXPECT_EQ(state_colour(2), (Rgba{245, 205, 0, 255}));
    EXPECT_EQ(state_colour(3), (Rgba{60, 150, 255, 255}));
    EXPECT_EQ(state_colour(9), (Rgba{160, 160, 160, 255}));
    EXPECT_STREQ(state_name(2), "reacquired");
    EXPECT_STREQ(state_name(7), "unknown");

    std::vector<live::SpotView> spots(3);
    spots[0] = {5, 10, 20, 0, false, false};
    spots[1] = {6, std::nanf(""), 20, 1, false, false};
    spots[2] = {7, 100, 50, 3, true, true};
    CameraMapping m;
    m.scale = 2;
    m.offset_x_px = 10;
    m.offset_y_px = 5;
    std::vector<Cross> out;
    layout_crosses(spots, m, 6, out);
    ASSERT_EQ(out.size(), 2U);  // the NaN spot is not drawn
    EXPECT_FLOAT_EQ(out[0].x_px, 10 + 10.5F * 2);
    EXPECT_FLOAT_EQ(out[0].y_px, 5 + 20.5F * 2);
    EXPECT_EQ(out[0].colour, state_colour(0));
    EXPECT_EQ(out[1].id, 7U);
    EXPECT_EQ(out[1].colour, state_colour(3));
    EXPECT_EQ(cross_under(out, out[1].x_px + 3, out[1].y_px - 3, 8), 1);
    EXPECT_EQ(cross_under(out, out[1].x_px + 9, out[1].y_px, 8), -1);

    const SpotCounts c = count_states(spots);
    EXPECT_EQ(c.tracked, 1U);
    EXPECT_EQ(c.lost, 1U);
    EXPECT_EQ(c.predicted, 1U);
    EXPECT_EQ(c.reacquired, 0U);
    EXPECT_EQ(c.merged, 1U);
    EXPECT_EQ(c.near_edge, 1U);
    EXPECT_EQ(c.total(), 3U);
}

TEST(Crosses, CameraExtentFromTheFeedOrTheSpots) {
    live::FeedSnapshot s;
    int w = 0;
    int h = 0;
    camera_extent(s, w, h);
    EXPECT_EQ(w, 640);
    EXPECT_EQ(h, 480);
    s.spots.push_back({1, 700.2F, 10, 0, false, false});
    camera_extent(s, w, h);
    EXPECT_EQ(w, 702);
    EXPECT_EQ(h, 480);
    s.camera_width_px = 320;
    s.camera_height_px = 240;
    camera_extent(s, w, h);
    EXPECT_EQ(w, 320);
    EXPECT_EQ(h, 240);
}

TEST(Readouts, FormatsRateLatencyAndWarnsOnLosses) {
    EXPECT_EQ(format_rate(59.94), "59.9 Hz");
    EXPECT_EQ(format_rate(-1), "-");
    EXPECT_EQ(format_rate(std::nan("")), "-");
    EXPECT_EQ(format_latency({}), "no samples yet");
    EXPECT_EQ(format_latency({1234, 2500, 3105, 77}), "p50 1.23  p99 2.50  max 3.10 ms (n 77)");

    live::FeedStats stats;
    stats.frame_rate_hz = 120;
    stats.frames = 10;
    stats.frames_skipped = 2;
    stats.device_state = "tracking";
    stats.source = "hidsock:/tmp/x";
    std::vector<ReadoutLine> lines = readout_lines(stats);
    ASSERT_EQ(lines.size(), 12U);
    EXPECT_EQ(lines[0].value, "hidsock:/tmp/x");
    EXPECT_EQ(lines[1].value, "tracking");
    EXPECT_EQ(lines[2].value, "none");
    EXPECT_FALSE(lines[2].warn);
    EXPECT_EQ(lines[3].value, "120.0 Hz");
    EXPECT_EQ(lines[7].label, "skipped (seq gaps)");
    EXPECT_EQ(lines[7].value, "2");
    EXPECT_TRUE(lines[7].warn);
    EXPECT_FALSE(lines[8].warn);  // incomplete 0
    EXPECT_EQ(lines[11].value, "off");
    stats.faults = "none";  // fault_names() of an empty mask
    EXPECT_FALSE(readout_lines(stats)[2].warn);
    stats.faults = "camera-timeout";
    stats.device_state.clear();
    stats.recording = true;
    lines = readout_lines(stats);
    EXPECT_EQ(lines[1].value, "replay");
    EXPECT_TRUE(lines[2].warn);
    EXPECT_EQ(lines[2].value, "camera-timeout");
    EXPECT_EQ(lines[11].value, "on");
}

TEST(FramebufferImage, FlipsRowsAndSwapsToBgr) {
    // 2 × 2, bottom row first: bottom-left red, bottom-right green, top-left
    // blue, top-right white.
    const std::vector<std::uint8_t> rgb = {255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255};
    const cv::Mat img = framebuffer_to_bgr(rgb, 2, 2);
    ASSERT_EQ(img.rows, 2);
    EXPECT_EQ(img.at<cv::Vec3b>(0, 0), cv::Vec3b(255, 0, 0));      // top-left blue (BGR)
    EXPECT_EQ(img.at<cv::Vec3b>(0, 1), cv::Vec3b(255, 255, 255));  // top-right white
    EXPECT_EQ(img.at<cv::Vec3b>(1, 0), cv::Vec3b(0, 0, 255));      // bottom-left red
    EXPECT_EQ(img.at<cv::Vec3b>(1, 1), cv::Vec3b(0, 255, 0));
    EXPECT_TRUE(framebuffer_to_bgr(rgb, 3, 2).empty());
    EXPECT_TRUE(write_png("/nonexistent-dir-emask/\x01/x.png", cv::Mat()).has_value());
}

}  // namespace
}  // namespace emask::host::view
