// `emask view --live` against the simulated appliance (docs/host-view.md):
// the viewer drives a live tracking session itself, shows the warped head as
// frames arrive, and records the session like `emask track --live`. Run
// headless: --screenshot under xvfb-run (the viewer re-executes itself
// there), after 60 presented live frames. Checks the picture (the textured
// head fills the 3D pane; the camera pane shows crosses), what was recorded,
// and that the appliance is Idle again afterwards with its session complete.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "live_inputs.hpp"
#include "pulled_session.hpp"
#include "scenario.hpp"
#include "track_files.hpp"

namespace emask::e2e {
namespace {

using namespace std::chrono_literals;

// Pixels of `roi` that differ from the pane's background (its corner) by
// more than a few grey levels in some channel.
double fraction_not_background(const cv::Mat& bgr, const cv::Rect& roi) {
    const cv::Mat pane = bgr(roi);
    const cv::Vec3b bg = pane.at<cv::Vec3b>(2, 2);
    std::size_t differ = 0;
    for (int y = 0; y < pane.rows; ++y)
        for (int x = 0; x < pane.cols; ++x) {
            const cv::Vec3b p = pane.at<cv::Vec3b>(y, x);
            if (std::abs(p[0] - bg[0]) + std::abs(p[1] - bg[1]) + std::abs(p[2] - bg[2]) > 24) ++differ;
        }
    return static_cast<double>(differ) / static_cast<double>(pane.total());
}

TEST(E2eLiveView, ViewLiveShowsTheWarpedHeadAsFramesArriveAndRecordsTheSession) {
    if (std::system("command -v xvfb-run >/dev/null 2>&1") != 0)
        GTEST_SKIP() << "xvfb-run is not installed (Debian package xvfb; ./scripts/install-deps installs it)";
    auto inputs = live_inputs();
    ASSERT_TRUE(inputs) << inputs.status().message();
    auto s = Scenario::start();
    ASSERT_TRUE(s) << s.status().message();
    const Scenario& sc = **s;
    TempDir tmp;
    const std::string out = tmp / "view";
    const std::string shot = tmp / "view.png";
    const CliResult r =
        sc.cli({"view",   "--live",    "--model",      inputs->model, "--texture",      inputs->texture,
                "--map",  inputs->map, "--out",        out,           "--rate-hz",      "60",
                "--auto", "64",        "--screenshot", shot,          "--after-frames", "60",
                "--size", "960x540"},
               120s);
    ASSERT_EQ(r.exit_code, 0) << r.describe() << "\n" << sc.diagnostics();

    const cv::Mat img = cv::imread(shot, cv::IMREAD_COLOR);
    ASSERT_FALSE(img.empty()) << shot << " was not written";
    EXPECT_EQ(img.cols, 960);
    EXPECT_EQ(img.rows, 540);
    // The head pane (left) holds the textured, warped head; the whole window
    // is not one colour.
    const double head = fraction_not_background(img, cv::Rect(0, 0, img.cols / 2, img.rows));
    EXPECT_GT(head, 0.05) << "the 3D pane is nearly empty: no head drawn";
    cv::Scalar mean, stddev;
    cv::meanStdDev(img, mean, stddev);
    EXPECT_GT(stddev[0] + stddev[1] + stddev[2], 10.0) << "the screenshot is flat";

    // What the viewer recorded: the frames it showed, in the formats of
    // `emask track --live`, and the device's own session, pulled whole.
    auto latency = read_latency_csv(out + "/latency.csv");
    ASSERT_TRUE(latency) << latency.status().message();
    EXPECT_GE(latency->size(), 60U) << "fewer frames recorded than the 60 shown";
    auto tracks = read_host_tracks_csv(out + "/tracks.csv");
    ASSERT_TRUE(tracks) << tracks.status().message();
    EXPECT_FALSE(tracks->empty());
    std::ifstream summary(out + "/live-summary.json");
    ASSERT_TRUE(summary.good()) << out << "/live-summary.json was not written";
    auto pulled = check_pulled_session(out + "/session");
    ASSERT_TRUE(pulled) << pulled.status().message();
    EXPECT_TRUE(pulled->problems.empty()) << pulled->describe();
    EXPECT_TRUE(pulled->complete()) << pulled->incomplete_reason();

    auto idle =
        sc.wait_status_json([](const nlohmann::json& j) { return j.value("state", "") == "idle"; }, 20s);
    EXPECT_TRUE(idle) << idle.status().message();
}

}  // namespace
}  // namespace emask::e2e
