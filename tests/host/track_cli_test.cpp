// `emask track` end to end: the real binary on generated PNG sequences.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct CliResult {
    int exit_code = -1;
    std::string err;
};

class TrackCli : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() /
               ("emask_track_cli_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(dir_);
        fs::create_directories(dir_ / "frames");
    }
    void TearDown() override { fs::remove_all(dir_); }

    std::string path(const std::string& name) const { return (dir_ / name).string(); }

    // Gaussian spots on a dark field, pixel values rounded.
    static cv::Mat spots_image(int w, int h, const std::vector<cv::Point2d>& spots, int depth = CV_8U,
                               double peak = 180) {
        cv::Mat m(h, w, depth, cv::Scalar(6));
        for (int y = 0; y < h; ++y) {
            for (int x = 0; x < w; ++x) {
                double v = 6;
                for (const auto& s : spots)
                    v += peak * std::exp(-((x - s.x) * (x - s.x) + (y - s.y) * (y - s.y)) / (2 * 1.6 * 1.6));
                if (depth == CV_8U)
                    m.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(std::round(v));
                else
                    m.at<std::uint16_t>(y, x) = cv::saturate_cast<std::uint16_t>(std::round(v));
            }
        }
        return m;
    }

    // frames/f_000.png ...: spot 0 moves right, spot 1 blinks out on frames 3 and 4.
    void write_sequence(int depth = CV_8U, int frames = 6) {
        for (int f = 0; f < frames; ++f) {
            std::vector<cv::Point2d> s = {{20.0 + 0.5 * f, 20.3}};
            if (f != 3 && f != 4) s.push_back({45.4, 30.6});
            char name[32];
            std::snprintf(name, sizeof name, "f_%03d.png", f);
            ASSERT_TRUE(cv::imwrite(path("frames/" + std::string(name)),
                                    spots_image(64, 48, s, depth, depth == CV_8U ? 180 : 3000)));
        }
    }

    void write_file(const std::string& name, const std::string& text) { std::ofstream(path(name)) << text; }

    CliResult run(const std::string& args) {
        const std::string err = path("stderr.txt");
        const std::string cmd =
            std::string("'") + EMASK_BIN + "' track " + args + " 2>'" + err + "' >/dev/null";
        CliResult r;
        const int status = std::system(cmd.c_str());
        r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        std::ifstream in(err);
        std::stringstream ss;
        ss << in.rdbuf();
        r.err = ss.str();
        return r;
    }

    std::vector<std::vector<std::string>> read_csv(const std::string& name) {
        std::ifstream in(path(name));
        std::vector<std::vector<std::string>> rows;
        std::string line;
        while (std::getline(in, line)) {
            std::vector<std::string> f;
            std::stringstream ls(line);
            std::string cell;
            while (std::getline(ls, cell, ',')) f.push_back(cell);
            rows.push_back(f);
        }
        return rows;
    }

    std::string frames_glob() const { return "'" + (dir_ / "frames" / "*.png").string() + "'"; }

    fs::path dir_;
};

TEST_F(TrackCli, TracksSeedsAndWritesEverySpotInEveryFrameIncludingLostOnes) {
    write_sequence();
    write_file("seeds.csv", "id,x,y\n4,21,19\n9,44,31\n");
    const CliResult r = run("--frames " + frames_glob() + " --init '" + path("seeds.csv") + "' --out '" +
                            path("t.csv") + "' --overlay '" + path("overlay") + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.err, "");
    const auto rows = read_csv("t.csv");
    ASSERT_EQ(rows.size(), 1u + 6 * 2);
    EXPECT_EQ(rows[0], (std::vector<std::string>{"frame", "id", "x", "y", "state", "intensity"}));
    std::string last_x, last_y;
    for (int f = 0; f < 6; ++f) {
        const auto& a = rows[1 + 2 * f];
        const auto& b = rows[2 + 2 * f];
        EXPECT_EQ(a[0], std::to_string(f));
        EXPECT_EQ(a[1], "4");
        EXPECT_EQ(a[4], "tracked");
        EXPECT_NEAR(std::stod(a[2]), 20.0 + 0.5 * f, 0.05);
        EXPECT_NEAR(std::stod(a[3]), 20.3, 0.05);
        EXPECT_EQ(a[2].substr(a[2].find('.') + 1).size(), 4u);  // fixed 4 decimals
        EXPECT_EQ(b[1], "9");
        if (f == 3 || f == 4) {
            EXPECT_EQ(b[4], "lost");
            EXPECT_EQ(b[2], last_x);  // last known position, never invented
            EXPECT_EQ(b[3], last_y);
            EXPECT_EQ(std::stod(b[5]), 0.0);
        } else {
            EXPECT_EQ(b[4], f == 5 ? "reacquired" : "tracked");
            EXPECT_NEAR(std::stod(b[2]), 45.4, 0.05);
            EXPECT_NEAR(std::stod(b[3]), 30.6, 0.05);
            EXPECT_GT(std::stod(b[5]), 1000.0);
            last_x = b[2];
            last_y = b[3];
        }
    }
    // One overlay per frame, same names, colour.
    for (int f = 0; f < 6; ++f) {
        char name[32];
        std::snprintf(name, sizeof name, "overlay/f_%03d.png", f);
        const cv::Mat o = cv::imread(path(name), cv::IMREAD_UNCHANGED);
        ASSERT_FALSE(o.empty()) << name;
        EXPECT_EQ(o.channels(), 3);
        EXPECT_EQ(o.cols, 64);
    }
}

TEST_F(TrackCli, AutoDetectsSixteenBitFramesInRasterOrder) {
    write_sequence(CV_16U, 3);
    const CliResult r =
        run("--frames " + frames_glob() + " --auto 5 --window 6 --out '" + path("t.csv") + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto rows = read_csv("t.csv");
    ASSERT_EQ(rows.size(), 1u + 3 * 2);
    EXPECT_EQ(rows[1][1], "0");  // (20, 20.3) comes first in raster order
    EXPECT_NEAR(std::stod(rows[1][2]), 20.0, 0.05);
    EXPECT_EQ(rows[2][1], "1");
    EXPECT_NEAR(std::stod(rows[2][2]), 45.4, 0.05);
}

TEST_F(TrackCli, ColourFramesAreConvertedToGray) {
    cv::Mat gray = spots_image(40, 40, {{20.2, 19.7}});
    cv::Mat colour;
    cv::merge(std::vector<cv::Mat>{gray, gray, gray}, colour);
    ASSERT_TRUE(cv::imwrite(path("frames/c.png"), colour));
    write_file("seeds.csv", "id,x,y\n1,20,20\n");
    const CliResult r = run("--frames " + frames_glob() + " --init '" + path("seeds.csv") + "' --out '" +
                            path("t.csv") + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto rows = read_csv("t.csv");
    ASSERT_EQ(rows.size(), 2u);
    EXPECT_NEAR(std::stod(rows[1][2]), 20.2, 0.05);
}

TEST_F(TrackCli, EveryBadInputGivesOneClearLineAndANonZeroExit) {
    write_sequence(CV_8U, 2);
    write_file("seeds.csv", "id,x,y\n1,20,20\n");
    write_file("outside.csv", "id,x,y\n1,20,20\n17,500,20\n");
    write_file("bad.csv", "id,x,y\n1,20,20\n2,abc,3\n");
    write_file("dup.csv", "id,x,y\n1,20,20\n1,30,30\n");
    const std::string seeds = " --init '" + path("seeds.csv") + "'";
    const std::string out = " --out '" + path("t.csv") + "'";
    fs::create_directories(dir_ / "odd");
    ASSERT_TRUE(cv::imwrite(path("odd/a.png"), spots_image(64, 48, {})));
    ASSERT_TRUE(cv::imwrite(path("odd/b.png"), spots_image(32, 24, {})));
    fs::create_directories(dir_ / "broken");
    ASSERT_TRUE(cv::imwrite(path("broken/a.png"), spots_image(64, 48, {})));
    write_file("broken/b.png", "this is not a png");

    struct Case {
        std::string args;
        std::string message;  // the line must contain this
    };
    const std::vector<Case> cases = {
        {"--frames '" + path("none/*.png") + "'" + seeds + out, "no frames match"},
        {"--frames '" + path("frames/*.jpg") + "'" + seeds + out, "no frames match"},
        {"--frames '" + path("odd/*.png") + "'" + seeds + out, "b.png' is 32x24 but the first frame"},
        {"--frames '" + path("broken/*.png") + "'" + seeds + out,
         "cannot read image '" + path("broken/b.png") + "'"},
        {"--frames " + frames_glob() + " --init '" + path("outside.csv") + "'" + out, "seed id 17"},
        {"--frames " + frames_glob() + " --init '" + path("bad.csv") + "'" + out, "bad.csv:3: x 'abc'"},
        {"--frames " + frames_glob() + " --init '" + path("dup.csv") + "'" + out,
         "dup.csv:3: duplicate seed id 1"},
        {"--frames " + frames_glob() + " --init '" + path("missing.csv") + "'" + out,
         "missing.csv: cannot open"},
        {"--frames " + frames_glob() + seeds + " --auto 3" + out, "exactly one of --init FILE or --auto N"},
        {"--frames " + frames_glob() + out, "exactly one of --init FILE or --auto N"},
        {"--frames " + frames_glob() + seeds, "--out is required"},
        {seeds + out, "--frames is required"},
        {"--frames " + frames_glob() + " --auto -2" + out, "--auto N needs"},
        {"--frames " + frames_glob() + seeds + " --window 99" + out, "--window PX needs"},
        {"--frames " + frames_glob() + seeds + " --out '" + path("no/such/dir/t.csv") + "'", "cannot write"},
        {"--frames '" + path("seeds.csv") + "'" + seeds + out,
         "cannot open '" + path("seeds.csv") + "' as a video"},
    };
    for (const Case& c : cases) {
        const CliResult r = run(c.args);
        EXPECT_NE(r.exit_code, 0) << c.args;
        EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << "\n got: " << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
        EXPECT_EQ(r.err.rfind("emask track: ", 0), 0u) << r.err;
    }
}

TEST_F(TrackCli, ReadsAVideoFile) {
    cv::VideoWriter writer(path("clip.avi"), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10,
                           cv::Size(64, 48), true);
    if (!writer.isOpened()) GTEST_SKIP() << "no FFmpeg video writer in this OpenCV";
    for (int f = 0; f < 4; ++f) {
        cv::Mat gray = spots_image(64, 48, {{20.0 + f, 20.0}, {45.0, 30.0}}), colour;
        cv::merge(std::vector<cv::Mat>{gray, gray, gray}, colour);
        writer.write(colour);
    }
    writer.release();
    const CliResult r = run("--frames '" + path("clip.avi") + "' --auto 2 --out '" + path("t.csv") +
                            "' --overlay '" + path("ov") + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto rows = read_csv("t.csv");
    ASSERT_EQ(rows.size(), 1u + 4 * 2);
    for (int f = 0; f < 4; ++f) {
        EXPECT_EQ(rows[1 + 2 * f][0], std::to_string(f));
        EXPECT_EQ(rows[1 + 2 * f][4], "tracked");
        EXPECT_NEAR(std::stod(rows[1 + 2 * f][2]), 20.0 + f, 0.2);  // JPEG-compressed: looser
    }
    EXPECT_TRUE(fs::exists(dir_ / "ov" / "frame_000003.png"));
}

TEST_F(TrackCli, NoSpotsOnABlackFirstFrameIsAnErrorForAuto) {
    ASSERT_TRUE(cv::imwrite(path("frames/a.png"), cv::Mat(32, 32, CV_8U, cv::Scalar(0))));
    const CliResult r = run("--frames " + frames_glob() + " --auto 4 --out '" + path("t.csv") + "'");
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.err.find("no spots detected on frame 0"), std::string::npos) << r.err;
}

TEST_F(TrackCli, BlackFramesWithSeedsAreAllLostNotACrash) {
    for (int f = 0; f < 2; ++f)
        ASSERT_TRUE(
            cv::imwrite(path("frames/" + std::to_string(f) + ".png"), cv::Mat(32, 32, CV_8U, cv::Scalar(0))));
    write_file("seeds.csv", "id,x,y\n1,10,10\n2,20,20\n");
    const CliResult r = run("--frames " + frames_glob() + " --init '" + path("seeds.csv") + "' --out '" +
                            path("t.csv") + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto rows = read_csv("t.csv");
    ASSERT_EQ(rows.size(), 5u);
    for (std::size_t i = 1; i < rows.size(); ++i) EXPECT_EQ(rows[i][4], "lost");
    EXPECT_EQ(rows[1][2], "10.0000");
}

}  // namespace
