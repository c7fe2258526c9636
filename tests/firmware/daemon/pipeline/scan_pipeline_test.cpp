#include "daemon/pipeline/scan_pipeline.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "pipeline_fixtures.hpp"

namespace emask::firmware::daemon {
namespace {

using test::TestImage;

constexpr std::uint32_t kWidth = 32;
constexpr std::uint32_t kRows = 8;

ScanPipelineConfig config(SlitPixelFormat format = SlitPixelFormat::kMono8, std::size_t max_frames = 4096) {
    ScanPipelineConfig c;
    c.geometry.columns_per_turn = 360;  // one column per degree
    c.geometry.width_px = kWidth;
    c.geometry.rows = kRows;
    c.geometry.format = format;
    c.geometry.slit_x_px = 16;
    c.geometry.margin_deg = 10;
    c.geometry.max_gap_columns = 3;
    c.max_frames = max_frames;
    return c;
}

drivers::AngleAt angle(double deg, drivers::AngleError error = drivers::AngleError::kOk) {
    drivers::AngleAt a;
    a.error = error;
    a.angle_deg = deg;
    a.wrapped_deg = std::fmod(deg, 360.0);
    a.velocity_deg_per_s = 50;
    return a;
}

drivers::FrameMeta meta(std::uint64_t frame) {
    drivers::FrameMeta m;
    m.sequence = 100 + frame;
    m.mid_exposure_us = 1'000'000 + 10'000 * frame;
    return m;
}

std::vector<std::string> lines_of(const std::string& text) {
    std::vector<std::string> out;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) out.push_back(line);
    return out;
}

TEST(PipelineScan, AFullTurnFillsEveryColumnAndCompletes) {
    ScanPipeline p(config());
    ASSERT_TRUE(p.ok());
    EXPECT_EQ(p.geometry_error(), "");
    p.begin();
    std::uint64_t frame = 0;
    double deg = 0;
    for (; deg <= 375.0; deg += 0.5, ++frame) {
        const TestImage img = test::flat_frame(kWidth, kRows, static_cast<std::uint8_t>(20 + frame % 200));
        const ScanFrameResult r = p.on_frame(img.view(), meta(frame), angle(deg));
        EXPECT_EQ(r.error, SlitScanError::kNone);
        EXPECT_EQ(r.angle_error, drivers::AngleError::kOk);
        // The last column needed is at 371°; later slits are past the end.
        EXPECT_EQ(r.used, deg <= 371.0) << deg;
    }
    EXPECT_TRUE(p.complete());
    EXPECT_DOUBLE_EQ(p.progress(), 1.0);
    const PanoramaResult result = p.finish();
    EXPECT_EQ(result.stats.columns_filled, 360u);
    EXPECT_EQ(result.stats.columns_void, 0u);
    for (std::uint8_t m : result.column_mask) EXPECT_EQ(m, 255);
    EXPECT_EQ(p.counters().frames, frame);
    EXPECT_EQ(p.counters().frames_used, 743u);  // 0..371 in 0.5° steps
    EXPECT_EQ(p.counters().frames_unreadable, 0u);
    const nlohmann::json j = p.summary_json();
    EXPECT_EQ(j["assembler"]["columns_filled"], 360);
    EXPECT_EQ(j["complete"], true);
}

TEST(PipelineScan, ProgressRisesFromZeroToOneWithTheAngleTravelled) {
    ScanPipeline p(config());
    p.begin();
    EXPECT_EQ(p.progress(), 0.0);
    const TestImage img = test::flat_frame(kWidth, kRows, 50);
    std::uint64_t frame = 0;
    for (double deg = 30; deg <= 30 + 180.0; deg += 1.0) p.on_frame(img.view(), meta(frame++), angle(deg));
    // 180° of the 371° the assembler needs (360 + 10 margin columns + 1).
    EXPECT_GT(p.progress(), 180.0 / 371.0 - 1e-9);
    EXPECT_LT(p.progress(), 180.0 / 371.0 + 1e-9);
    EXPECT_FALSE(p.complete());
    // Turning backwards (negative direction) counts the same way.
    ScanPipeline n(config());
    n.begin();
    for (double deg = 0; deg >= -90.0; deg -= 1.0) n.on_frame(img.view(), meta(frame++), angle(deg));
    EXPECT_GT(n.progress(), 90.0 / 371.0 - 1e-9);
    EXPECT_LT(n.progress(), 90.0 / 371.0 + 1e-9);
}

TEST(PipelineScan, AnAngleGapLeavesItsColumnsVoid) {
    ScanPipeline p(config());
    p.begin();
    const TestImage img = test::flat_frame(kWidth, kRows, 90);
    std::uint64_t frame = 0;
    for (double deg = 0; deg <= 100.0; deg += 0.5) p.on_frame(img.view(), meta(frame++), angle(deg));
    for (double deg = 130; deg <= 380.0; deg += 0.5) p.on_frame(img.view(), meta(frame++), angle(deg));
    EXPECT_TRUE(p.complete());
    const PanoramaResult r = p.finish();
    EXPECT_EQ(r.stats.gaps_not_bridged, 1u);
    EXPECT_EQ(r.column_mask[100], 255);
    for (int k = 101; k <= 130; ++k) EXPECT_EQ(r.column_mask[k], 0) << k;
    EXPECT_EQ(r.column_mask[131], 255);
    EXPECT_EQ(r.stats.columns_void, 30u);
    EXPECT_EQ(r.pixels[115], 0);   // row 0, void column 115
    EXPECT_EQ(r.pixels[200], 90);  // row 0, filled column 200
}

TEST(PipelineScan, AngleErrorsAreCountedLoggedAndNotUsed) {
    ScanPipeline p(config());
    p.begin();
    const TestImage img = test::flat_frame(kWidth, kRows, 70);
    EXPECT_TRUE(p.on_frame(img.view(), meta(0), angle(10.0)).used);
    const ScanFrameResult bad = p.on_frame(img.view(), meta(1), angle(10.5, drivers::AngleError::kGap));
    EXPECT_FALSE(bad.used);
    EXPECT_EQ(bad.angle_error, drivers::AngleError::kGap);
    EXPECT_FALSE(p.on_frame(img.view(), meta(2), angle(0, drivers::AngleError::kTooNew)).used);
    EXPECT_TRUE(p.on_frame(img.view(), meta(3), angle(11.25)).used);
    EXPECT_EQ(p.counters().angle_errors, 2u);
    EXPECT_EQ(p.counters().frames_used, 2u);
    EXPECT_EQ(p.counters().frames, 4u);

    const std::vector<std::string> rows = lines_of(p.angles_csv());
    ASSERT_EQ(rows.size(), 5u);
    EXPECT_EQ(rows[0], "frame,angle_deg,mid_exposure_us,sequence,used,angle_error");
    EXPECT_EQ(rows[1], "0,10,1000000,100,1,ok");
    EXPECT_EQ(rows[2], "1,,1010000,101,0,gap");
    EXPECT_EQ(rows[3], "2,,1020000,102,0,too-new");
    EXPECT_EQ(rows[4], "3,11.25,1030000,103,1,ok");
}

TEST(PipelineScan, UnreadableFramesAreCountedAndLogged) {
    ScanPipeline p(config());
    p.begin();
    const TestImage yuyv = test::flat_frame(kWidth, kRows, 60, drivers::PixelFormat::kYuyv);  // luma step 2
    const TestImage rgb = test::flat_frame(kWidth, kRows, 60, drivers::PixelFormat::kRgb888);
    const TestImage wrong_size = test::flat_frame(kWidth + 2, kRows, 60);
    const TestImage good = test::flat_frame(kWidth, kRows, 60);
    EXPECT_FALSE(p.on_frame(yuyv.view(), meta(0), angle(1)).used);
    EXPECT_FALSE(p.on_frame(rgb.view(), meta(1), angle(2)).used);
    const ScanFrameResult r = p.on_frame(wrong_size.view(), meta(2), angle(3));
    EXPECT_EQ(r.error, SlitScanError::kSizeMismatch);
    EXPECT_TRUE(p.on_frame(good.view(), meta(3), angle(4)).used);
    EXPECT_EQ(p.counters().frames_unreadable, 3u);
    EXPECT_EQ(p.counters().frames_used, 1u);
    // Only the readable frame is in the `emask slitscan` angles file.
    EXPECT_EQ(p.slitscan_angles_csv(), "frame,angle_deg\n0,4\n");
    EXPECT_EQ(lines_of(p.angles_csv()).size(), 5u);
}

TEST(PipelineScan, RgbFramesAreAssembledAndBeginStartsAfresh) {
    ScanPipeline p(config(SlitPixelFormat::kRgb888));
    p.begin();
    const TestImage rgb = test::flat_frame(kWidth, kRows, 33, drivers::PixelFormat::kRgb888);
    for (int i = 0; i < 10; ++i) EXPECT_TRUE(p.on_frame(rgb.view(), meta(i), angle(i * 0.75)).used);
    const TestImage mono = test::flat_frame(kWidth, kRows, 33);
    EXPECT_FALSE(p.on_frame(mono.view(), meta(10), angle(9)).used);
    EXPECT_EQ(p.counters().frames_unreadable, 1u);
    const PanoramaResult r = p.finish();
    EXPECT_EQ(r.channels, 3u);
    EXPECT_EQ(r.stats.columns_filled, 7u);  // columns 0..6 (0 .. 6.75°)
    EXPECT_EQ(r.pixels[3 * 3 + 1], 33);
    p.begin();
    EXPECT_EQ(p.counters().frames, 0u);
    EXPECT_EQ(p.progress(), 0.0);
    EXPECT_EQ(p.angles_csv(), "frame,angle_deg,mid_exposure_us,sequence,used,angle_error\n");
    EXPECT_TRUE(p.on_frame(rgb.view(), meta(0), angle(0)).used);  // not "already finished"
}

TEST(PipelineScan, TheAngleLogIsBoundedAndOverflowIsCounted) {
    ScanPipeline p(config(SlitPixelFormat::kMono8, 4));
    p.begin();
    const TestImage img = test::flat_frame(kWidth, kRows, 10);
    for (int i = 0; i < 6; ++i) p.on_frame(img.view(), meta(i), angle(i));
    EXPECT_EQ(p.counters().frames_used, 6u);
    EXPECT_EQ(p.counters().angles_not_logged, 2u);
    EXPECT_EQ(lines_of(p.angles_csv()).size(), 1u + 4u);
}

TEST(PipelineScan, ABadGeometryIsReportedAndNothingIsUsed) {
    ScanPipelineConfig c = config();
    c.geometry.slit_x_px = 40;  // outside the 32 px frame
    ScanPipeline p(c);
    EXPECT_FALSE(p.ok());
    EXPECT_NE(p.geometry_error(), "");
    p.begin();
    const TestImage img = test::flat_frame(kWidth, kRows, 10);
    const ScanFrameResult r = p.on_frame(img.view(), meta(0), angle(1));
    EXPECT_FALSE(r.used);
    EXPECT_EQ(r.error, SlitScanError::kBadGeometry);
    EXPECT_EQ(p.progress(), 0.0);
    EXPECT_FALSE(p.complete());
}

}  // namespace
}  // namespace emask::firmware::daemon
