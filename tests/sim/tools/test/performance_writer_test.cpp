// The performance files: frames, seeds `emask track` accepts, truth, and a
// landmark layout the warp map can take.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <toml++/toml.h>
#include <opencv2/imgcodecs.hpp>

#include "io/seed_csv.hpp"
#include "performance_writer.hpp"

namespace emask::sim::tools {
namespace {

namespace fs = std::filesystem;

PerformanceOptions small(const std::string& name) {
    PerformanceOptions o;
    o.out_dir = (fs::temp_directory_path() / name).string();
    fs::remove_all(o.out_dir);
    o.frames = 3;
    o.camera.width_px = 320;
    o.camera.height_px = 256;
    o.camera.focal_px = 1100.0;
    o.camera.cx_px = 159.5;
    o.camera.cy_px = 127.5;
    o.subject.data_dir = EMASK_SIM_DATA_DIR;
    o.subject.performance = "dao";
    return o;
}

std::vector<std::string> lines_of(const fs::path& path) {
    std::ifstream in(path);
    std::vector<std::string> out;
    for (std::string line; std::getline(in, line);) {
        out.push_back(line);
    }
    return out;
}

TEST(PerformanceWriter, WritesFramesSeedsTruthAndLandmarks) {
    PerformanceOptions o = small("emask_sim_perf_test");
    o.photo = true;
    auto summary = write_performance(o);
    ASSERT_TRUE(summary) << summary.status().message();
    EXPECT_EQ(summary->frames, 3);
    const fs::path dir(o.out_dir);
    for (int f = 0; f < 3; ++f) {
        char name[32];
        std::snprintf(name, sizeof name, "frame_%05d.png", f);
        const cv::Mat frame = cv::imread((dir / name).string(), cv::IMREAD_UNCHANGED);
        ASSERT_FALSE(frame.empty()) << name;
        EXPECT_EQ(frame.type(), CV_8UC1);
        EXPECT_EQ(frame.cols, 320);
        EXPECT_EQ(frame.rows, 256);
        double max_dn = 0;
        cv::minMaxLoc(frame, nullptr, &max_dn);
        EXPECT_GT(max_dn, 100.0);  // the dots shine
        std::snprintf(name, sizeof name, "photo_%05d.png", f);
        const cv::Mat photo = cv::imread((dir / "photo" / name).string(), cv::IMREAD_UNCHANGED);
        ASSERT_FALSE(photo.empty()) << name;
        EXPECT_EQ(photo.type(), CV_8UC3);
    }
    EXPECT_FALSE(fs::exists(dir / "frame_00003.png"));
    // The seeds parse with `emask track`'s reader and are frame 0's visible dots.
    const host::SeedCsv seeds = host::read_seed_csv((dir / "init.csv").string());
    ASSERT_TRUE(seeds.ok()) << seeds.error;
    EXPECT_EQ(seeds.seeds.size(), summary->seeds);
    // The committed subject has 74 dots (docs/sim/render.md); this small
    // camera sees the face but not all of the forehead.
    constexpr std::size_t kDots = 74;
    EXPECT_GE(seeds.seeds.size(), 30U);
    EXPECT_LT(seeds.seeds.size(), kDots);
    const auto truth = lines_of(dir / "truth.csv");
    ASSERT_EQ(truth.size(), 1 + 3 * kDots);
    EXPECT_EQ(truth[0], "frame,id,x,y,visible");
    std::size_t visible0 = 0;
    for (std::size_t i = 1; i <= kDots; ++i) {
        visible0 += truth[i].back() == '1' ? 1 : 0;
    }
    EXPECT_EQ(visible0, seeds.seeds.size());
    // The layout: 7 landmarks, inside the frame, with model coordinates on the face.
    const toml::table doc = toml::parse_file((dir / "landmarks.toml").string());
    const toml::array* list = doc["layout"]["landmark"].as_array();
    ASSERT_NE(list, nullptr);
    ASSERT_EQ(list->size(), 7U);
    for (const auto& node : *list) {
        const toml::table& t = *node.as_table();
        ASSERT_TRUE(t["name"].is_string());
        const double x = t["image_px"][0].value_or(-1.0);
        const double y = t["image_px"][1].value_or(-1.0);
        const double theta = t["model"][0].value_or(999.0);
        const double y_mm = t["model"][1].value_or(999.0);
        EXPECT_GT(x, 0.0);
        EXPECT_LT(x, 320.0);
        EXPECT_GT(y, 0.0);
        EXPECT_LT(y, 256.0);
        EXPECT_GT(theta, -60.0);
        EXPECT_LT(theta, 60.0);
        EXPECT_GT(y_mm, -60.0);
        EXPECT_LT(y_mm, 100.0);
    }
}

TEST(PerformanceWriter, RefusesBadOptionsAndUnwritableFolders) {
    PerformanceOptions o = small("emask_sim_perf_bad");
    o.frames = 0;
    auto zero = write_performance(o);
    ASSERT_FALSE(zero);
    EXPECT_EQ(zero.status().code(), drivers::StatusCode::kInvalidArgument);
    o.frames = 1;
    const fs::path file = fs::temp_directory_path() / "emask_sim_perf_file";
    std::ofstream(file) << "x";
    o.out_dir = (file / "sub").string();
    auto unwritable = write_performance(o);
    ASSERT_FALSE(unwritable);
    EXPECT_EQ(unwritable.status().code(), drivers::StatusCode::kIo);
    o = small("emask_sim_perf_bad");
    o.subject.data_dir = "/nonexistent";
    auto missing = write_performance(o);
    ASSERT_FALSE(missing);
    EXPECT_NE(missing.status().message().find("/nonexistent"), std::string::npos)
        << missing.status().message();
}

}  // namespace
}  // namespace emask::sim::tools
