// `emask view` end to end under Xvfb: a small synthetic head replayed from a
// tracks CSV, screenshots checked for the textured head, the crosses where
// the tracks put them (in the state's colour), and the warp's motion between
// two frames. Skipped (with the reason) only when xvfb-run is not installed.
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "../warp/synthetic_model.hpp"
#include "modelio/model_io.hpp"
#include "view/crosses.hpp"
#include "view/window_layout.hpp"

namespace emask::host::view {
namespace {

namespace fs = std::filesystem;

constexpr int kWidthPx = 640;
constexpr int kHeightPx = 480;
// Spot 1 holds still, then moves over 10 frames, then holds. A neutral
// screenshot is the first frame presented at kSlowFps (the window opens
// before the replay starts, so it is frame 0 or so: 6 s of margin for a
// loaded machine); a moved one is the last frame of a fast replay asked for
// more frames than it has (the screenshot then shows its end, whatever the
// machine's speed).
constexpr int kNeutralFrames = 60;
constexpr int kFrames = 100;
constexpr int kSlowFps = 10;
constexpr int kFastFps = 400;

struct CliRun {
    int status = -1;
    std::string output;  // stdout and stderr
};

CliRun run(const std::string& command) {
    FILE* p = popen((command + " 2>&1").c_str(), "r");
    CliRun r;
    char buf[512];
    while (p && fgets(buf, sizeof buf, p)) r.output += buf;
    const int rc = p ? pclose(p) : -1;
    r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
    return r;
}

bool have_xvfb_run() { return std::system("command -v xvfb-run >/dev/null 2>&1") == 0; }

// Spot positions per frame (camera px): 1 moves right and up after the
// neutral frames; 2 stays, tracked; 3 stays, lost; 4 stays, reacquired.
cv::Point2f spot1_at(int frame) {
    const float t = std::clamp(static_cast<float>(frame - kNeutralFrames) / 10.0F, 0.0F, 1.0F);
    return {320.0F + 15.0F * t, 240.0F - 10.0F * t};
}

// The frame number from "screenshot PATH frame_seq N frames K".
std::optional<int> shown_frame(const std::string& output) {
    const std::size_t at = output.find("frame_seq ");
    if (at == std::string::npos) return std::nullopt;
    return std::atoi(output.c_str() + at + 10);
}

// A pixel within `radius` of (x, y) whose colour is within `tolerance` of c.
bool colour_near(const cv::Mat& img, float x, float y, const Rgba& c, int radius = 2, int tolerance = 45) {
    for (int dy = -radius; dy <= radius; ++dy)
        for (int dx = -radius; dx <= radius; ++dx) {
            const int px = static_cast<int>(std::floor(x)) + dx;
            const int py = static_cast<int>(std::floor(y)) + dy;
            if (px < 0 || py < 0 || px >= img.cols || py >= img.rows) continue;
            const cv::Vec3b v = img.at<cv::Vec3b>(py, px);  // BGR
            if (std::abs(v[2] - c.r) <= tolerance && std::abs(v[1] - c.g) <= tolerance &&
                std::abs(v[0] - c.b) <= tolerance)
                return true;
        }
    return false;
}

class ViewScreenshot : public ::testing::Test {
protected:
    void SetUp() override {
        if (!have_xvfb_run()) GTEST_SKIP() << "xvfb-run is not installed (Debian package xvfb)";
        dir_ = fs::temp_directory_path() / ("emask_view_shot_" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
        model::HeadModel m = warp::test::synthetic_model(64, 96, false);
        // Vertical stripes of four colours (the warp's sideways motion shows)
        // crossed by a horizontal band.
        m.texture = cv::Mat(64, 128, CV_8UC3);
        const cv::Vec3b colours[4] = {{40, 60, 220}, {60, 200, 240}, {230, 120, 40}, {90, 220, 90}};
        for (int r = 0; r < m.texture.rows; ++r)
            for (int c = 0; c < m.texture.cols; ++c)
                m.texture.at<cv::Vec3b>(r, c) =
                    (r / 8) % 4 == 0 ? cv::Vec3b(250, 250, 250) : colours[(c / 4) % 4];
        const auto e = model::save_model(m, (dir_ / "model").string() + "/");
        ASSERT_FALSE(e.has_value()) << e->message();

        std::ofstream tracks(dir_ / "tracks.csv");
        tracks << "frame,id,x,y,state,intensity\n";
        for (int f = 0; f < kFrames; ++f) {
            const cv::Point2f p = spot1_at(f);
            tracks << f << ",1," << p.x << "," << p.y << ",tracked,200\n";
            tracks << f << ",2,160,120,tracked,200\n";
            tracks << f << ",3,480,360,lost,0\n";
            tracks << f << ",4,480,120,reacquired,180\n";
        }
        std::ofstream(dir_ / "map.toml") << "[defaults]\nradius_mm = 30\ngain = [1.0, -1.0]\n"
                                            "[lost]\npolicy = \"hold\"\n"
                                            "[[spot]]\nid = 1\ntheta_deg = 0\ny_mm = 40\n";
    }
    void TearDown() override {
        if (!dir_.empty()) fs::remove_all(dir_);
    }

    CliRun screenshot(const std::string& name, int after_frames, int fps) const {
        std::ostringstream cmd;
        cmd << "xvfb-run -a -s '-screen 0 1280x800x24' " << EMASK_BIN << " view --model " << (dir_ / "model")
            << " --map " << (dir_ / "map.toml") << " --tracks " << (dir_ / "tracks.csv") << " --fps " << fps
            << " --camera-size 640x480 --size " << kWidthPx << "x" << kHeightPx << " --screenshot "
            << (dir_ / name) << " --after-frames " << after_frames;
        return run(cmd.str());
    }

    fs::path dir_;
};

TEST_F(ViewScreenshot, ShowsTheTexturedHeadCrossesAndTheWarpMoving) {
    const CliRun a = screenshot("a.png", 1, kSlowFps);
    ASSERT_EQ(a.status, 0) << a.output;
    const CliRun b = screenshot("b.png", 1000, kFastFps);
    ASSERT_EQ(b.status, 0) << b.output;
    EXPECT_NE(b.output.find("the feed ended after"), std::string::npos) << b.output;
    const std::optional<int> frame_a = shown_frame(a.output);
    const std::optional<int> frame_b = shown_frame(b.output);
    ASSERT_TRUE(frame_a && frame_b) << a.output << b.output;
    // a: still neutral; b: the last frame, the move done.
    ASSERT_LT(*frame_a, kNeutralFrames) << "the first frame came more than 6 s late: " << a.output;
    ASSERT_EQ(*frame_b, kFrames - 1) << b.output;

    const cv::Mat img_a = cv::imread((dir_ / "a.png").string());
    const cv::Mat img_b = cv::imread((dir_ / "b.png").string());
    ASSERT_EQ(img_a.cols, kWidthPx);
    ASSERT_EQ(img_a.rows, kHeightPx);
    ASSERT_EQ(img_b.cols, kWidthPx);
    ASSERT_EQ(img_b.rows, kHeightPx);

    const WindowLayout layout = layout_window(kWidthPx, kHeightPx);
    // The head: most of a central box is not the background, and it is
    // textured (several colours), not a flat grey.
    const cv::Rect head_box(static_cast<int>(layout.head.width_px / 2) - 40, kHeightPx / 2 - 40, 80, 80);
    const cv::Mat centre = img_b(head_box);
    int not_background = 0;
    for (int r = 0; r < centre.rows; ++r)
        for (int c = 0; c < centre.cols; ++c) {
            const cv::Vec3b v = centre.at<cv::Vec3b>(r, c);
            if (std::abs(v[0] - 40) + std::abs(v[1] - 40) + std::abs(v[2] - 40) > 30) ++not_background;
        }
    EXPECT_GT(not_background, centre.rows * centre.cols * 9 / 10);
    EXPECT_LE(not_background, centre.rows * centre.cols);
    cv::Scalar mean;
    cv::Scalar stddev;
    cv::meanStdDev(centre, mean, stddev);
    EXPECT_GT(stddev[0] + stddev[1] + stddev[2], 60.0);  // stripes, not one colour
    EXPECT_LT(stddev[0] + stddev[1] + stddev[2], 450.0);
    // The corner of the head viewport is background.
    const cv::Vec3b corner = img_b.at<cv::Vec3b>(5, 5);
    EXPECT_NEAR(corner[0], 40, 3);
    EXPECT_NEAR(corner[1], 40, 3);
    EXPECT_NEAR(corner[2], 40, 3);

    // Crosses where the shown frame's tracks put them, in their state's colour.
    const CameraMapping m = fit_camera(640, 480, layout.camera_panel);
    for (const auto& [img, frame] : {std::pair{img_a, *frame_a}, std::pair{img_b, *frame_b}}) {
        const cv::Point2f p1 = spot1_at(frame);
        EXPECT_TRUE(colour_near(img, m.to_panel_x(p1.x), m.to_panel_y(p1.y), state_colour(0)))
            << "spot 1, frame " << frame;
        EXPECT_TRUE(colour_near(img, m.to_panel_x(160), m.to_panel_y(120), state_colour(0)));
        EXPECT_TRUE(colour_near(img, m.to_panel_x(480), m.to_panel_y(360), state_colour(1)));
        EXPECT_TRUE(colour_near(img, m.to_panel_x(480), m.to_panel_y(120), state_colour(2)));
        // An arm of the cross, 5 px to the right of spot 2's centre.
        EXPECT_TRUE(colour_near(img, m.to_panel_x(160) + 5, m.to_panel_y(120), state_colour(0), 1));
        // And nothing where there is no spot: the camera image is black there.
        EXPECT_FALSE(colour_near(img, m.to_panel_x(320), m.to_panel_y(400), state_colour(0), 3));
        EXPECT_FALSE(colour_near(img, m.to_panel_x(320), m.to_panel_y(400), state_colour(1), 3));
    }
    // Spot 1 moved 15 camera px right between a and b: its cross did too.
    const cv::Point2f start = spot1_at(0);
    EXPECT_FALSE(
        colour_near(img_b, m.to_panel_x(start.x) - 4, m.to_panel_y(start.y) + 3, state_colour(0), 0));

    // The warp moved the face where spot 1's kernel is (θ = 0, the middle of
    // the head viewport), and only there: a local warp.
    cv::Mat diff;
    cv::absdiff(img_a(cv::Rect(0, 0, static_cast<int>(layout.head.width_px), kHeightPx)),
                img_b(cv::Rect(0, 0, static_cast<int>(layout.head.width_px), kHeightPx)), diff);
    int changed = 0;
    double sum_x = 0;
    for (int r = 0; r < diff.rows; ++r)
        for (int c = 0; c < diff.cols; ++c) {
            const cv::Vec3b v = diff.at<cv::Vec3b>(r, c);
            if (v[0] + v[1] + v[2] > 60) {
                ++changed;
                sum_x += c;
            }
        }
    const int total = diff.rows * diff.cols;
    EXPECT_GT(changed, total / 400) << "the warp did not move the head";
    EXPECT_LT(changed, total / 4) << "more than a local warp changed";
    ASSERT_GT(changed, 0);
    const double mean_x = sum_x / changed;
    EXPECT_GT(mean_x, layout.head.width_px / 3);
    EXPECT_LT(mean_x, layout.head.width_px * 2 / 3);
}

TEST_F(ViewScreenshot, SameFrameGivesTheSameHead) {
    // The control for the difference above: two runs that both show a
    // neutral frame draw the same head, pixel for pixel.
    const CliRun a = screenshot("a.png", 1, kSlowFps);
    const CliRun b = screenshot("b.png", 3, kSlowFps);
    ASSERT_EQ(a.status, 0) << a.output;
    ASSERT_EQ(b.status, 0) << b.output;
    ASSERT_LT(shown_frame(b.output).value_or(kFrames), kNeutralFrames) << b.output;
    const cv::Mat img_a = cv::imread((dir_ / "a.png").string());
    const cv::Mat img_b = cv::imread((dir_ / "b.png").string());
    ASSERT_FALSE(img_a.empty());
    ASSERT_FALSE(img_b.empty());
    const WindowLayout layout = layout_window(kWidthPx, kHeightPx);
    const cv::Rect head(0, 0, static_cast<int>(layout.head.width_px), kHeightPx);
    EXPECT_EQ(cv::norm(img_a(head), img_b(head), cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace emask::host::view
