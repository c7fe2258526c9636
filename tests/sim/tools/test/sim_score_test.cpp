// emask-sim-score's scoring on synthetic truth and tracks whose errors are
// known, its readers' errors, the side-by-side inputs and the times file
// of emask-sim-performance --times.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "demo_truth_model.hpp"
#include "performance_writer.hpp"
#include "sim_score_performer.hpp"
#include "sim_score_tracking.hpp"

namespace emask::sim::tools {
namespace {

namespace fs = std::filesystem;
namespace dt = firmware::daemon::testing;

struct TempDir {
    fs::path path;
    TempDir() {
        char tmpl[] = "/tmp/emask-sim-score-test-XXXXXX";
        path = mkdtemp(tmpl);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
};

void write_file(const fs::path& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary);
    out << text;
}

std::string read_file(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// A truth frame with dots at (100 k, 50) for k = 0..n-1; dot `hidden` is not visible.
ScoredTruthFrame truth_frame(std::uint64_t seq, std::int64_t mid_us, int n, int hidden = -1) {
    ScoredTruthFrame f;
    f.frame.seq = seq;
    f.frame.fate = "delivered";
    f.frame.mid_exposure_us = static_cast<drivers::MonotonicUs>(mid_us);
    f.frame.reported_mid_exposure_us = static_cast<drivers::MonotonicUs>(mid_us);
    f.performance_time_s = static_cast<double>(seq) / 60.0;
    f.angle_rad = 0.25;
    for (int k = 0; k < n; ++k) f.frame.dots.push_back({k, 100.0 * k, 50.0, k != hidden, 200.0});
    return f;
}

TEST(SimScoreTracking, KnownOffsetsGiveTheirRmsMedianAndP95) {
    TruthByTime truth;
    std::map<int, LiveFrame> frames;
    std::map<int, std::vector<TrackSpot>> tracks;
    // 10 frames, 4 dots each; spot k is off by 0.1·(k+1) px in x.
    for (int f = 0; f < 10; ++f) {
        const std::int64_t mid = 1'000'000 + 16'667LL * f;
        truth[mid] = truth_frame(static_cast<std::uint64_t>(f), mid, 4);
        frames[f] = LiveFrame{static_cast<std::uint32_t>(f), mid};
        for (int k = 0; k < 4; ++k) tracks[f].push_back({k, 100.0 * k + 0.1 * (k + 1), 50.0, "tracked"});
    }
    const TrackingScore s = score_tracking(tracks, frames, truth, {});
    EXPECT_EQ(s.frames, 10U);
    EXPECT_EQ(s.frames_matched, 10U);
    EXPECT_EQ(s.seq_mismatches, 0U);
    EXPECT_EQ(s.spots_measured, 40U);
    EXPECT_EQ(s.spots_matched, 40U);
    const double rms = std::sqrt((0.01 + 0.04 + 0.09 + 0.16) / 4.0);
    EXPECT_NEAR(s.rms_px, rms, 1e-9);
    EXPECT_NEAR(s.median_px, 0.25, 1e-9);  // between 0.2 and 0.3
    EXPECT_GT(s.p95_px, 0.3);
    EXPECT_LE(s.p95_px, 0.4 + 1e-9);
    EXPECT_NEAR(s.max_px, 0.4, 1e-9);
    EXPECT_DOUBLE_EQ(s.matched_fraction, 1.0);
    EXPECT_DOUBLE_EQ(s.coverage, 1.0);
}

TEST(SimScoreTracking, OutliersLostSpotsAndUnknownFramesAreNotMatched) {
    TruthByTime truth;
    truth[500] = truth_frame(7, 500, 3, /*hidden=*/2);
    truth[900] = truth_frame(3, 900, 3);
    std::map<int, LiveFrame> frames{{0, {7, 500}}, {1, {8, 900}}, {2, {9, 12345}}};
    std::map<int, std::vector<TrackSpot>> tracks;
    tracks[0] = {{0, 0.5, 50.0, "tracked"},       // 0.5 px
                 {1, 100.0, 55.0, "reacquired"},  // 5 px: beyond the radius
                 {2, 200.0, 50.0, "tracked"},     // its dot is hidden: the nearest visible is 100 px away
                 {3, 0.0, 50.0, "lost"}};         // not a measurement
    tracks[1] = {{0, 0.0, 51.0, "tracked"}};      // 1 px; the truth's seq is 3, the stream said 8
    tracks[2] = {{0, 0.0, 50.0, "tracked"}};      // no truth at that mid-exposure
    tracks[3] = {{0, 0.0, 50.0, "tracked"}};      // not in latency.csv
    const TrackingScore s = score_tracking(tracks, frames, truth, {});
    EXPECT_EQ(s.frames, 4U);
    EXPECT_EQ(s.frames_matched, 2U);
    EXPECT_EQ(s.seq_mismatches, 1U);
    EXPECT_EQ(s.spots_measured, 4U);
    EXPECT_EQ(s.spots_matched, 2U);
    EXPECT_EQ(s.visible_dots, 2U + 3U);
    EXPECT_EQ(s.dots_covered, 2U);
    EXPECT_DOUBLE_EQ(s.matched_fraction, 0.5);
    EXPECT_NEAR(s.rms_px, std::sqrt((0.25 + 1.0) / 2.0), 1e-9);
    EXPECT_NEAR(s.max_px, 1.0, 1e-9);
    // A wider radius takes the 5 px one in too.
    const TrackingScore wide = score_tracking(tracks, frames, truth, {6.0});
    EXPECT_EQ(wide.spots_matched, 3U);
    EXPECT_NEAR(wide.max_px, 5.0, 1e-9);
}

TEST(SimScoreTracking, QuantileInterpolates) {
    EXPECT_DOUBLE_EQ(quantile({}, 0.5), 0.0);
    EXPECT_DOUBLE_EQ(quantile({3.0, 1.0, 2.0}, 0.5), 2.0);
    EXPECT_DOUBLE_EQ(quantile({1.0, 2.0}, 0.5), 1.5);
    EXPECT_DOUBLE_EQ(quantile({1.0, 2.0, 3.0}, 1.0), 3.0);
    EXPECT_DOUBLE_EQ(quantile({1.0, 2.0, 3.0}, 0.0), 1.0);
}

TEST(SimScoreReaders, LatencyFramesByIndexOrSeq) {
    const std::string csv =
        "frame_seq,mid_exposure_us,received_us,warped_us\n40,1000,1500,1700\n42,1033,1540,1800\n";
    auto by_index = read_live_frames(csv, FrameKey::kIndex);
    ASSERT_TRUE(by_index) << by_index.status().message();
    ASSERT_EQ(by_index->size(), 2U);
    EXPECT_EQ(by_index->at(1).frame_seq, 42U);
    EXPECT_EQ(by_index->at(1).mid_exposure_us, 1033);
    auto relative = read_live_frames(csv, FrameKey::kRelative);
    ASSERT_TRUE(relative);
    EXPECT_EQ(relative->count(0), 1U);
    EXPECT_EQ(relative->at(2).frame_seq, 42U);
    EXPECT_EQ(relative->count(1), 0U);  // seq 41 was not streamed
    auto own = read_live_frames("frame,frame_seq,mid_exposure_us\n5,40,1000\n", FrameKey::kSeq);
    ASSERT_TRUE(own);
    EXPECT_EQ(own->at(5).frame_seq, 40U);
    auto by_seq = read_live_frames(csv, FrameKey::kSeq);
    ASSERT_TRUE(by_seq);
    EXPECT_EQ(by_seq->count(40), 1U);
    EXPECT_EQ(by_seq->at(42).mid_exposure_us, 1033);

    auto no_column = read_live_frames("frame_seq,received_us\n1,2\n", FrameKey::kIndex);
    ASSERT_FALSE(no_column);
    EXPECT_NE(no_column.status().message().find("mid_exposure_us"), std::string::npos);
    auto bad = read_live_frames("frame_seq,mid_exposure_us\n1,2\nx,3\n", FrameKey::kIndex);
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.status().message().find("line 3"), std::string::npos) << bad.status().message();
}

TEST(SimScoreReaders, TracksCsvNeedsItsColumnsAndNumbers) {
    auto ok = read_track_spots(
        "frame,id,x,y,state,intensity\n0,1,2.5,3.5,tracked,10\n0,2,4,5,lost,0\n2,1,6,7,tracked,9\n");
    ASSERT_TRUE(ok) << ok.status().message();
    ASSERT_EQ(ok->size(), 2U);
    EXPECT_EQ(ok->at(0).size(), 2U);
    EXPECT_DOUBLE_EQ(ok->at(2)[0].y_px, 7.0);
    EXPECT_EQ(ok->at(0)[1].state, "lost");
    EXPECT_FALSE(read_track_spots("frame,id,x,y\n0,1,2,3\n"));
    auto bad = read_track_spots("frame,id,x,y,state\n0,1,2,nan?,tracked\n");
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.status().message().find("line 2"), std::string::npos) << bad.status().message();
}

TEST(SimScoreReaders, TruthByTimeKeysOnReportedMidExposureAndSkipsAPartialLine) {
    TempDir dir;
    write_file(
        dir.path / "frames.jsonl",
        R"({"seq":0,"fate":"delivered","mid_exposure_us":1000,"reported_mid_exposure_us":1003,"angle_deg":90,"angle_rad":1.5707963,"performance_time_s":0.5,"dots":[{"id":4,"x":1.5,"y":2.5,"visible":true,"peak":9}]})"
        "\n"
        R"({"seq":1,"fate":"delivered","mid_exposure_us":2000,"reported_mid_exposure_us":2000,"angle_deg":0,"performance_time_s":0.6,"dots":[]})"
        "\n"
        R"({"seq":2,"fate":"deliv)");
    auto truth = read_truth_by_time(dir.path.string());
    ASSERT_TRUE(truth) << truth.status().message();
    ASSERT_EQ(truth->size(), 2U);
    ASSERT_EQ(truth->count(1003), 1U);
    const ScoredTruthFrame& f = truth->at(1003);
    EXPECT_DOUBLE_EQ(f.performance_time_s, 0.5);
    EXPECT_NEAR(f.angle_rad, 1.5707963, 1e-12);
    ASSERT_EQ(f.frame.dots.size(), 1U);
    EXPECT_EQ(f.frame.dots[0].id, 4);
    EXPECT_DOUBLE_EQ(truth->at(2000).performance_time_s, 0.6);

    EXPECT_EQ(read_truth_by_time((dir.path / "nowhere").string()).status().code(),
              drivers::StatusCode::kNotFound);
    write_file(dir.path / "frames.jsonl", "{\"seq\":0}\n");
    auto broken = read_truth_by_time(dir.path.string());
    ASSERT_FALSE(broken);
    EXPECT_NE(broken.status().message().find("line 1"), std::string::npos) << broken.status().message();
}

TEST(SimScorePerformer, RenumbersTheRenderedFramesInTimesTracksAndLinks) {
    TempDir dir;
    const fs::path warped = dir.path / "warped";
    fs::create_directories(warped);
    write_file(warped / "frame_00002.png", "two");
    write_file(warped / "frame_00004.png", "four");
    write_file(warped / "frame_00009.png", "no tracks");
    write_file(warped / "notes.txt", "ignored");
    TruthByTime truth;
    std::map<int, LiveFrame> frames;
    std::map<int, std::vector<TrackSpot>> tracks;
    for (int f = 0; f < 6; ++f) {
        const std::int64_t mid = 10'000 + 1000LL * f;
        truth[mid] = truth_frame(static_cast<std::uint64_t>(f + 20), mid, 2);
        frames[f] = LiveFrame{static_cast<std::uint32_t>(f + 20), mid};
        tracks[f] = {{1, 1.0 * f, 2.0, "tracked"}};
    }
    const fs::path out = dir.path / "sbs";
    auto n = write_performer_inputs(tracks, frames, truth, warped.string(), out.string(), 0);
    ASSERT_TRUE(n) << n.status().message();
    EXPECT_EQ(*n, 2U);
    EXPECT_EQ(read_file(out / "warped" / "frame_00000.png"), "two");
    EXPECT_EQ(read_file(out / "warped" / "frame_00001.png"), "four");
    EXPECT_FALSE(fs::exists(out / "warped" / "frame_00002.png"));
    const std::string times = read_file(out / "times.csv");
    EXPECT_NE(times.find("0,0.3666666"), std::string::npos) << times;  // seq 22 at 60 Hz
    EXPECT_NE(times.find(",22,12000\n"), std::string::npos) << times;
    EXPECT_NE(times.find("1,0.4,0.25,24,14000\n"), std::string::npos) << times;
    EXPECT_EQ(read_file(out / "tracks.csv"), "frame,id,x,y,state\n0,1,2,2,tracked\n1,1,4,2,tracked\n");

    // The times file is what emask-sim-performance --times reads.
    auto parsed = read_frame_times((out / "times.csv").string());
    ASSERT_TRUE(parsed) << parsed.status().message();
    ASSERT_EQ(parsed->size(), 2U);
    EXPECT_NEAR((*parsed)[1].performance_time_s, 0.4, 1e-12);
    EXPECT_DOUBLE_EQ((*parsed)[1].turntable_angle_rad, 0.25);

    auto one = write_performer_inputs(tracks, frames, truth, warped.string(), out.string(), 1);
    ASSERT_TRUE(one);
    EXPECT_EQ(*one, 1U);
    EXPECT_FALSE(fs::exists(out / "warped" / "frame_00001.png"));
    auto none = write_performer_inputs(tracks, frames, truth, (dir.path / "empty").string(), out.string(), 0);
    EXPECT_FALSE(none);
}

TEST(SimPerformanceTimes, BadTimesFilesNameTheLineOrColumn) {
    TempDir dir;
    EXPECT_EQ(read_frame_times((dir.path / "none.csv").string()).status().code(),
              drivers::StatusCode::kNotFound);
    write_file(dir.path / "a.csv", "frame,angle_rad\n0,1\n");
    auto no_col = read_frame_times((dir.path / "a.csv").string());
    ASSERT_FALSE(no_col);
    EXPECT_NE(no_col.status().message().find("performance_time_s"), std::string::npos);
    write_file(dir.path / "b.csv", "performance_time_s\n0.5\n1.5x\n");
    auto bad = read_frame_times((dir.path / "b.csv").string());
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.status().message().find("line 3"), std::string::npos) << bad.status().message();
    write_file(dir.path / "c.csv", "performance_time_s\n-1\n");
    EXPECT_FALSE(read_frame_times((dir.path / "c.csv").string()));
    write_file(dir.path / "d.csv", "performance_time_s\n");
    EXPECT_FALSE(read_frame_times((dir.path / "d.csv").string()));
}

TEST(SimScoreCli, BadArgumentsExitTwoAndMissingFilesOne) {
    const std::string tool = EMASK_SIM_SCORE;
    EXPECT_EQ(WEXITSTATUS(std::system((tool + " 2>/dev/null").c_str())), 2);  // no subcommand
    EXPECT_EQ(WEXITSTATUS(std::system((tool + " tracking --tracks x 2>/dev/null").c_str())), 2);
    EXPECT_EQ(WEXITSTATUS(std::system((tool + " tracking --tracks x --latency y --truth z --frame-key up "
                                              "2>/dev/null")
                                          .c_str())),
              2);
    EXPECT_EQ(WEXITSTATUS(std::system((tool + " --help >/dev/null").c_str())), 0);

    TempDir dir;
    write_file(dir.path / "s.json",
               R"({"frames": 12, "latency": {"p99_us": 812.5}, "device": "hidsock:/x"})");
    const std::string get = tool + " get " + (dir.path / "s.json").string();
    EXPECT_EQ(WEXITSTATUS(std::system((get + " latency.p99_us > " + (dir.path / "o").string()).c_str())), 0);
    EXPECT_EQ(read_file(dir.path / "o"), "812.5\n");
    EXPECT_EQ(WEXITSTATUS(std::system((get + " device > " + (dir.path / "o").string()).c_str())), 0);
    EXPECT_EQ(read_file(dir.path / "o"), "hidsock:/x\n");
    EXPECT_EQ(WEXITSTATUS(std::system((get + " frames > " + (dir.path / "o").string()).c_str())), 0);
    EXPECT_EQ(read_file(dir.path / "o"), "12\n");
    EXPECT_EQ(WEXITSTATUS(std::system((get + " latency.p50_us 2>/dev/null").c_str())), 1);
    EXPECT_EQ(WEXITSTATUS(std::system(
                  (tool + " tracking --tracks /nonexistent --latency /x --truth /y 2>/dev/null").c_str())),
              1);
}

// A cylinder of radius 100 mm for |Y| <= 80 mm, void elsewhere.
dt::CylinderTruth cylinder_truth() {
    dt::CylinderTruth t;
    t.columns = 64;
    t.rows = 401;
    t.y_top_mm = 200;
    t.y_step_mm = 1;
    t.radius_mm.assign(static_cast<std::size_t>(t.columns) * t.rows, 0.0F);
    for (std::uint32_t r = 0; r < t.rows; ++r)
        if (std::abs(t.y_top_mm - r * t.y_step_mm) <= 80.0)
            for (std::uint32_t c = 0; c < t.columns; ++c) t.radius_mm[r * t.columns + c] = 100.0F;
    return t;
}

TEST(SimTruthModel, RowsRegisterWithThePanoramaAtTheReferenceRadius) {
    TruthModelOptions o;
    o.columns = 32;
    o.rows = 100;
    o.panorama_rows = 400;
    o.camera.focal_px = 2000;
    o.camera.cy_px = 199.5;
    o.camera.distance_mm = 1000;
    auto m = truth_model(cylinder_truth(), o);
    ASSERT_TRUE(m) << m.status().message();
    EXPECT_DOUBLE_EQ(m->reference_radius_mm, 100.0);  // the median of the band |Y| < 60 mm
    const double s = 900.0 / 2000.0;                  // mm per panorama row at R_ref
    EXPECT_NEAR(m->y_top_mm, 199.5 * s, 1e-9);
    EXPECT_NEAR(m->y_step_mm, 4 * s, 1e-9);
    // Panorama row y (texel row y) shows Y = (cy - y) s; the model's texel row y
    // is at y_top - y * rows / height * y_step: the same line.
    for (int y : {0, 57, 399})
        EXPECT_NEAR(m->y_top_mm - y * 100.0 / 400.0 * m->y_step_mm, (199.5 - y) * s, 1e-9);
    // 100 mm inside |Y| <= 80, void outside (up to one truth row of blur at the edge).
    std::size_t inside = 0, outside = 0;
    for (int r = 0; r < m->rows; ++r) {
        const double y = m->y_top_mm - r * m->y_step_mm;
        const float v = m->radius_mm[static_cast<std::size_t>(r) * 32];
        if (std::abs(y) < 79) {
            EXPECT_FLOAT_EQ(v, 100.0F) << "Y " << y;
            ++inside;
        } else if (std::abs(y) > 81) {
            EXPECT_EQ(v, 0.0F) << "Y " << y;
            ++outside;
        }
    }
    EXPECT_GT(inside, 70U);
    EXPECT_GT(outside, 5U);
    EXPECT_GT(m->valid_fraction, 0.7);
    EXPECT_LT(m->valid_fraction, 0.95);

    TempDir dir;
    ASSERT_TRUE(write_model_directory(*m, (dir.path / "model").string()));
    EXPECT_TRUE(fs::exists(dir.path / "model" / "range.png"));
    const std::string sidecar = read_file(dir.path / "model" / "range.png.json");
    EXPECT_NE(sidecar.find("\"emask-range-image\""), std::string::npos);
    EXPECT_NE(sidecar.find("\"rows\": 100"), std::string::npos) << sidecar;
}

TEST(SimTruthModel, RefusesAnEmptyTruthAndBadSizes) {
    TruthModelOptions o;
    dt::CylinderTruth empty = cylinder_truth();
    std::fill(empty.radius_mm.begin(), empty.radius_mm.end(), 0.0F);
    auto none = truth_model(empty, o);
    ASSERT_FALSE(none);
    EXPECT_NE(none.status().message().find("reference radius"), std::string::npos);
    o.rows = 2;
    EXPECT_FALSE(truth_model(cylinder_truth(), o));
}

}  // namespace
}  // namespace emask::sim::tools
