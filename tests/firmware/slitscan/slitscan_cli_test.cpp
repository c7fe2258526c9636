// `emask slitscan` end to end: the real binary on generated PNGs + angles.csv.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct CliResult {
    int exit_code = -1;
    std::string out;
    std::string err;
};

class SlitscanCli : public ::testing::Test {
protected:
    void SetUp() override {
        char tmpl[] = "/tmp/emask_slitscan_cli_XXXXXX";
        ASSERT_NE(::mkdtemp(tmpl), nullptr);
        dir_ = tmpl;
        fs::create_directories(dir_ / "frames");
    }
    void TearDown() override { fs::remove_all(dir_); }

    std::string path(const std::string& name) const { return (dir_ / name).string(); }

    // Frame i at angle a_i: 16×6, the slit column (7.5 → columns 7 and 8)
    // holds 2·a in row 0 (a ≤ 120°), other columns 0. Colour frames carry
    // the same in R and 255 − that in B.
    void write_frames(const std::vector<double>& angles, bool colour = false) {
        std::ofstream csv(path("angles.csv"));
        csv << "frame,angle_deg\n";
        for (std::size_t i = 0; i < angles.size(); ++i) {
            cv::Mat m(6, 16, colour ? CV_8UC3 : CV_8UC1, cv::Scalar::all(0));
            const auto v = static_cast<std::uint8_t>(std::lround(2 * angles[i]));
            for (int x = 7; x <= 8; ++x) {
                if (colour) {
                    m.at<cv::Vec3b>(0, x) = cv::Vec3b(static_cast<std::uint8_t>(255 - v), 0, v);  // B G R
                } else {
                    m.at<std::uint8_t>(0, x) = v;
                }
            }
            char name[32];
            std::snprintf(name, sizeof name, "f_%03zu.png", i);
            ASSERT_TRUE(cv::imwrite(path("frames/" + std::string(name)), m));
            csv << i << "," << angles[i] << "\n";
        }
    }

    void write_file(const std::string& name, const std::string& text) { std::ofstream(path(name)) << text; }

    CliResult run(const std::string& args) {
        const std::string cmd = std::string("'") + EMASK_BIN + "' slitscan " + args + " >'" +
                                path("stdout.txt") + "' 2>'" + path("stderr.txt") + "'";
        CliResult r;
        const int status = std::system(cmd.c_str());
        r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        r.out = slurp(path("stdout.txt"));
        r.err = slurp(path("stderr.txt"));
        return r;
    }

    static std::string slurp(const std::string& p) {
        std::ifstream in(p);
        std::stringstream ss;
        ss << in.rdbuf();
        return ss.str();
    }

    std::string frames_arg() const { return "--frames '" + path("frames/*.png") + "'"; }

    fs::path dir_;
};

// 0°, 1°, ... 30° with 12 columns per turn (30° each): columns 0 and 1 are
// on frames, the rest void.
TEST_F(SlitscanCli, WritesPanoramaMaskAndStats) {
    std::vector<double> angles;
    for (int i = 0; i <= 40; ++i) angles.push_back(i * 1.0);
    write_frames(angles);
    const CliResult r = run(frames_arg() + " --angles '" + path("angles.csv") +
                            "' --columns 36 --max-gap 2 --out '" + path("pano.png") + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const cv::Mat pano = cv::imread(path("pano.png"), cv::IMREAD_UNCHANGED);
    const cv::Mat mask = cv::imread(path("pano_mask.png"), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(pano.cols, 36);
    ASSERT_EQ(pano.rows, 6);
    ASSERT_EQ(pano.channels(), 1);
    ASSERT_EQ(mask.size(), pano.size());
    // Column k (10° each) holds 2·(10k) for k = 0..4 (0°..40°).
    for (int k = 0; k < 36; ++k) {
        const bool filled = k <= 4;
        EXPECT_EQ(mask.at<std::uint8_t>(3, k), filled ? 255 : 0) << k;
        EXPECT_EQ(pano.at<std::uint8_t>(0, k), filled ? 20 * k : 0) << k;
        EXPECT_EQ(pano.at<std::uint8_t>(1, k), 0) << k;
    }
    EXPECT_NE(r.out.find("columns_filled=5 columns_void=31"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("used=41"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("slit_x_px=7.500"), std::string::npos) << r.out;
}

TEST_F(SlitscanCli, ColourAndSubPixelSlit) {
    write_frames({0.0, 10.0, 20.0, 30.0}, true);
    // --slit-x 8.75 samples columns 8 (slit) and 9 (black): 0.25 of the slit.
    const CliResult r = run(frames_arg() + " --angles '" + path("angles.csv") +
                            "' --columns 36 --slit-x 8.75 --max-gap 1.5 --out '" + path("p.png") + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const cv::Mat pano = cv::imread(path("p.png"), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(pano.channels(), 3);
    for (int k = 0; k <= 3; ++k) {
        const cv::Vec3b bgr = pano.at<cv::Vec3b>(0, k);
        EXPECT_NEAR(bgr[2], 0.25 * 20 * k, 0.51) << k;          // R
        EXPECT_NEAR(bgr[0], 0.25 * (255 - 20 * k), 0.51) << k;  // B
    }
    EXPECT_TRUE(fs::exists(path("p_mask.png")));
}

TEST_F(SlitscanCli, AngleFileErrorsNameFileAndLine) {
    write_frames({0.0, 1.0, 2.0});
    const std::string base = frames_arg() + " --columns 36 --out '" + path("pano.png") + "' --angles ";
    write_file("bad_header.csv", "frame,angle\n0,0\n1,1\n2,2\n");
    CliResult r = run(base + path("bad_header.csv"));
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.err.find("bad_header.csv line 1: header is 'frame,angle'"), std::string::npos) << r.err;

    write_file("bad_number.csv", "frame,angle_deg\n0,0\n1,1.5x\n2,2\n");
    r = run(base + path("bad_number.csv"));
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.err.find("bad_number.csv line 3: angle_deg '1.5x' is not a finite number"), std::string::npos)
        << r.err;

    write_file("nan.csv", "frame,angle_deg\n0,0\n1,nan\n2,2\n");
    r = run(base + path("nan.csv"));
    EXPECT_NE(r.err.find("nan.csv line 3"), std::string::npos) << r.err;

    write_file("short.csv", "frame,angle_deg\n0,0\n1,1\n");
    r = run(base + path("short.csv"));
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.err.find("short.csv: 2 angle rows but 3 frames"), std::string::npos) << r.err;

    write_file("long.csv", "frame,angle_deg\n0,0\n1,1\n2,2\n3,3\n");
    r = run(base + path("long.csv"));
    EXPECT_NE(r.err.find("long.csv line 5: more rows than the 3 frames"), std::string::npos) << r.err;

    write_file("order.csv", "frame,angle_deg\n0,0\n2,1\n1,2\n");
    r = run(base + path("order.csv"));
    EXPECT_NE(r.err.find("order.csv line 3: frame '2' is not row 1 ('f_001.png'"), std::string::npos)
        << r.err;

    write_file("names.csv", "frame,angle_deg\nf_000.png,0\nf_001.png,1\r\nf_002.png,2\n");
    r = run(base + path("names.csv"));
    EXPECT_EQ(r.exit_code, 0) << r.err;

    r = run(base + path("missing.csv"));
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.err.find("cannot read the angles file"), std::string::npos) << r.err;
}

TEST_F(SlitscanCli, FlagAndFrameErrorsNameTheThing) {
    write_frames({0.0, 1.0, 2.0});
    const std::string a = " --angles '" + path("angles.csv") + "'";
    const std::string out = " --out '" + path("pano.png") + "'";
    CliResult r = run(frames_arg() + a + " --columns 1" + out);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.err.find("--columns N needs 2 <= N <= 65536, got 1"), std::string::npos) << r.err;
    r = run(frames_arg() + a + " --columns 36 --slit-x 15.5" + out);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.err.find("--slit-x 15.5 (band 1 px) is outside the columns 0..15"), std::string::npos)
        << r.err;
    r = run(frames_arg() + a + " --columns 36");
    EXPECT_NE(r.err.find("--out is required"), std::string::npos) << r.err;
    r = run("--frames '" + path("nothing/*.png") + "'" + a + " --columns 36" + out);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.err.find("no frames match"), std::string::npos) << r.err;
    // A frame of another size.
    ASSERT_TRUE(cv::imwrite(path("frames/f_001.png"), cv::Mat(7, 16, CV_8UC1, cv::Scalar(0))));
    r = run(frames_arg() + a + " --columns 36" + out);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.err.find("f_001.png' is 16x7 but the first frame"), std::string::npos) << r.err;
    // A file that is not an image.
    write_file("frames/f_002.png", "not a png");
    ASSERT_TRUE(cv::imwrite(path("frames/f_001.png"), cv::Mat(6, 16, CV_8UC1, cv::Scalar(0))));
    r = run(frames_arg() + a + " --columns 36" + out);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.err.find("cannot read image '" + path("frames/f_002.png") + "'"), std::string::npos) << r.err;
}

}  // namespace
