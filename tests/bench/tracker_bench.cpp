// Speed and precision of the spot tracker against what a typical integrator
// writes with OpenCV, on rendered 1456 x 1088 8-bit frames (the Raspberry Pi
// Global Shutter sensor) with 64 and 128 spots.
//
//   BM_Track            tracking mode: seeded spots moving ~0.4 px per frame
//                       (8 pre-rendered frames, cycled; the motion is periodic
//                       over 8 frames so the cycle has no jump)
//   BM_Detect           full-frame detect_and_seed()
//   BM_OpenCvCcl        cv::threshold + cv::connectedComponentsWithStats,
//                       centroid from its centroids output (binary centroid)
//   BM_OpenCvCclMoments the same plus cv::moments on each component's bounding
//                       box of the threshold-to-zero image (intensity weighted)
//
// Precision (RMS error against truth, on the same noisy frames) is computed
// once per workload outside the timed loops and shown as the rms_px counter.
// After the runs a summary prints per-frame CPU times, the speed ratios
// (baseline / tracker) and precision ratios, all from this run. OpenCV is
// limited to one thread: the targets are for one core.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "emask/test_support/scene.hpp"
#include "emask/tracker/tracker.hpp"

namespace {

namespace ts = emask::test_support;
namespace et = emask::tracker;

constexpr int kWidth = 1456;
constexpr int kHeight = 1088;
constexpr int kFrames = 8;
constexpr double kPeakDn = 200.0;
// The baseline's fixed threshold: what an integrator picks by eye for this
// stream (background ~5-15 DN, spot peaks ~200 DN).
constexpr double kBaselineThresholdDn = 60.0;
constexpr int kBaselineMinAreaPx = 3;  // drops hot pixels
constexpr double kThresholdSweepDn[] = {15.0, 20.0, 25.0, 30.0, 40.0, 60.0, 100.0};

struct Workload {
    std::vector<ts::Frame> frames;
    std::vector<et::Seed> seeds;
    double rms_track_px = 0;
    double rms_ccl_px = 0;
    double rms_moments_px = 0;
    std::size_t missed_ccl = 0;
    std::vector<double> sweep_rms_px;  // per kThresholdSweepDn, weighted baseline
    std::vector<std::size_t> sweep_missed;
};

ts::Scene bench_scene(int spots) {
    ts::Scene s;
    s.width_px = kWidth;
    s.height_px = kHeight;
    s.frame_count = kFrames;
    s.seed = 0xBE7C4 + static_cast<std::uint64_t>(spots);
    s.sensor = {8, 8.0, 3.0, 4.0, 255.0, true};  // 8 e-/DN, read 3 e-, black 4 DN
    s.background = {5.0, 0.004, 0.002};
    ts::Random rng(s.seed);
    const ts::SpotShape shape = ts::GaussianSpot{1.8};
    s.spots =
        ts::grid_of_spots(spots, kWidth, kHeight, 24, shape, ts::flux_for_peak(shape, kPeakDn), 4.0, rng);
    for (auto& spot : s.spots) {
        spot.trajectory.amplitude_x_px = 0.5;
        spot.trajectory.amplitude_y_px = 0.5;
        spot.trajectory.period_frames = kFrames;
        spot.trajectory.phase_x_rad = rng.uniform(0.0, 2.0 * std::numbers::pi);
        spot.trajectory.phase_y_rad = rng.uniform(0.0, 2.0 * std::numbers::pi);
    }
    return s;
}

et::Gray8View view(const ts::Frame& f) { return {f.data8(), f.width_px, f.height_px, f.stride_bytes}; }
cv::Mat mat(const ts::Frame& f) {
    return cv::Mat(f.height_px, f.width_px, CV_8UC1, const_cast<std::uint8_t*>(f.data8()),
                   static_cast<std::size_t>(f.stride_bytes));
}

// The baseline, as an integrator would write it. Buffers persist across calls
// (OpenCV reuses a Mat of the right size), as they would in a capture loop.
struct OpenCvBaseline {
    double threshold_dn = kBaselineThresholdDn;
    cv::Mat binary, tozero, labels, stats, centroids;
    std::vector<cv::Point2d> out;

    const std::vector<cv::Point2d>& run(const cv::Mat& frame, bool weighted) {
        cv::threshold(frame, binary, threshold_dn, 255, cv::THRESH_BINARY);
        const int n = cv::connectedComponentsWithStats(binary, labels, stats, centroids, 8, CV_32S);
        if (weighted) cv::threshold(frame, tozero, threshold_dn, 255, cv::THRESH_TOZERO);
        out.clear();
        for (int i = 1; i < n; ++i) {
            if (stats.at<int>(i, cv::CC_STAT_AREA) < kBaselineMinAreaPx) continue;
            if (!weighted) {
                out.emplace_back(centroids.at<double>(i, 0), centroids.at<double>(i, 1));
                continue;
            }
            const cv::Rect box(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                               stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
            const cv::Moments m = cv::moments(tozero(box), false);
            if (m.m00 <= 0) continue;
            out.emplace_back(box.x + m.m10 / m.m00, box.y + m.m01 / m.m00);
        }
        return out;
    }
};

// RMS distance from each truth to its nearest measurement (within 3 px);
// truths without one are counted as missed.
double rms_against_truth(const std::vector<ts::SpotTruth>& truth, const std::vector<cv::Point2d>& found,
                         double& sum_sq, std::size_t& n, std::size_t& missed) {
    for (const auto& t : truth) {
        double best = 9.0;
        for (const auto& p : found)
            best = std::min(best, (p.x - t.x_px) * (p.x - t.x_px) + (p.y - t.y_px) * (p.y - t.y_px));
        if (best >= 9.0) {
            ++missed;
            continue;
        }
        sum_sq += best;
        ++n;
    }
    return n > 0 ? std::sqrt(sum_sq / static_cast<double>(n)) : 0.0;
}

Workload& workload(int spots) {
    static std::map<int, std::unique_ptr<Workload>> cache;
    auto& slot = cache[spots];
    if (slot) return *slot;
    slot = std::make_unique<Workload>();
    Workload& w = *slot;
    w.frames = ts::SceneRenderer(bench_scene(spots)).render_all();
    for (const auto& t : w.frames[0].truth) w.seeds.push_back({t.id, t.x_px + 0.5, t.y_px - 0.5});

    // Tracker precision: three passes over the cycle, the first discarded.
    et::Tracker tracker;
    tracker.reserve(kWidth, kHeight);
    tracker.set_seeds(w.seeds);
    double sum_sq = 0;
    std::size_t n = 0;
    for (int k = 0; k < 3 * kFrames; ++k) {
        const ts::Frame& f = w.frames[static_cast<std::size_t>(k % kFrames)];
        const auto out = tracker.track(view(f));
        if (k < kFrames) continue;
        for (const auto& sp : out) {
            if (sp.state == et::SpotState::kLost) continue;
            const ts::SpotTruth* t = f.find(sp.id);
            sum_sq += (sp.x_px - t->x_px) * (sp.x_px - t->x_px) + (sp.y_px - t->y_px) * (sp.y_px - t->y_px);
            ++n;
        }
    }
    w.rms_track_px = n > 0 ? std::sqrt(sum_sq / static_cast<double>(n)) : 0.0;

    OpenCvBaseline baseline;
    // Precision of the weighted baseline if the integrator had picked another
    // threshold (not timed; the timed baseline uses kBaselineThresholdDn).
    for (const double threshold : kThresholdSweepDn) {
        OpenCvBaseline b;
        b.threshold_dn = threshold;
        double s = 0;
        std::size_t m = 0;
        std::size_t missed = 0;
        double rms = 0;
        for (const auto& f : w.frames) rms = rms_against_truth(f.truth, b.run(mat(f), true), s, m, missed);
        w.sweep_rms_px.push_back(rms);
        w.sweep_missed.push_back(missed);
    }
    for (const bool weighted : {false, true}) {
        double s = 0;
        std::size_t m = 0;
        std::size_t missed = 0;
        double rms = 0;
        for (const auto& f : w.frames)
            rms = rms_against_truth(f.truth, baseline.run(mat(f), weighted), s, m, missed);
        (weighted ? w.rms_moments_px : w.rms_ccl_px) = rms;
        if (!weighted) w.missed_ccl = missed;
    }
    return w;
}

void set_counters(benchmark::State& state, int spots, double rms_px) {
    state.counters["spots"] = spots;
    if (rms_px > 0) state.counters["rms_px"] = rms_px;
    state.counters["frames/s"] =
        benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_Track(benchmark::State& state) {
    const int spots = static_cast<int>(state.range(0));
    Workload& w = workload(spots);
    et::Tracker tracker;
    tracker.reserve(kWidth, kHeight);
    tracker.set_seeds(w.seeds);
    for (const auto& f : w.frames) tracker.track(view(f));  // acquisition, learns sizes
    std::size_t k = 0;
    for (auto _ : state) {
        const auto out = tracker.track(view(w.frames[k]));
        benchmark::DoNotOptimize(out.data());
        k = (k + 1) % kFrames;
    }
    set_counters(state, spots, w.rms_track_px);
}

void BM_Detect(benchmark::State& state) {
    const int spots = static_cast<int>(state.range(0));
    Workload& w = workload(spots);
    et::TrackerConfig config;
    config.max_spots = 256;
    et::Tracker tracker(config);
    tracker.reserve(kWidth, kHeight);
    std::size_t found = 0;
    for (auto _ : state) {
        found = tracker.detect_and_seed(view(w.frames[0]));
        benchmark::DoNotOptimize(found);
    }
    set_counters(state, spots, 0.0);
    state.counters["found"] = static_cast<double>(found);
}

void baseline(benchmark::State& state, bool weighted) {
    const int spots = static_cast<int>(state.range(0));
    Workload& w = workload(spots);
    OpenCvBaseline b;
    std::size_t k = 0;
    for (auto _ : state) {
        const auto& out = b.run(mat(w.frames[k]), weighted);
        benchmark::DoNotOptimize(out.data());
        k = (k + 1) % kFrames;
    }
    set_counters(state, spots, weighted ? w.rms_moments_px : w.rms_ccl_px);
}
void BM_OpenCvCcl(benchmark::State& state) { baseline(state, false); }
void BM_OpenCvCclMoments(benchmark::State& state) { baseline(state, true); }

BENCHMARK(BM_Track)->Arg(64)->Arg(128)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Detect)->Arg(64)->Arg(128)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OpenCvCcl)->Arg(64)->Arg(128)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OpenCvCclMoments)->Arg(64)->Arg(128)->Unit(benchmark::kMicrosecond);

// Collects the per-frame real time of every run so that main() can print the
// ratios of this run.
class SummaryReporter : public benchmark::ConsoleReporter {
public:
    SummaryReporter() : ConsoleReporter(OO_Tabular) {}  // no colour codes in CTest logs
    void ReportRuns(const std::vector<Run>& runs) override {
        for (const auto& r : runs) {
            if (r.error_occurred || r.run_type != Run::RT_Iteration) continue;
            const double to_us = 1e6 / benchmark::GetTimeUnitMultiplier(r.time_unit);
            const std::string key = r.run_name.function_name + "/" + r.run_name.args;
            cpu_us[key].push_back(r.GetAdjustedCPUTime() * to_us);
            real_us[key].push_back(r.GetAdjustedRealTime() * to_us);
        }
        ConsoleReporter::ReportRuns(runs);
    }
    // Median over repetitions (one value without --benchmark_repetitions).
    static double median(const std::map<std::string, std::vector<double>>& m, const std::string& key) {
        const auto it = m.find(key);
        if (it == m.end() || it->second.empty()) return 0.0;
        std::vector<double> v = it->second;
        std::sort(v.begin(), v.end());
        return v[v.size() / 2];
    }
    double cpu(const char* function, int spots) const { return median(cpu_us, key(function, spots)); }
    double real(const char* function, int spots) const { return median(real_us, key(function, spots)); }

private:
    static std::string key(const char* function, int spots) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "%s/%d", function, spots);
        return buf;
    }
    std::map<std::string, std::vector<double>> cpu_us;
    std::map<std::string, std::vector<double>> real_us;
};

const char* verdict(bool met) { return met ? "met" : "NOT met"; }

void print_summary(const SummaryReporter& rep) {
    std::printf(
        "\nSummary: CPU time per frame on one core (OpenCV limited to 1 thread), 1456x1088 8-bit;\n"
        "ratios from this run; rms = RMS error against truth on the same noisy frames\n");
    std::printf("%6s %9s %9s %9s %10s %9s %9s %8s %8s %8s %7s\n", "spots", "track_us", "detect_us", "ccl_us",
                "ccl_mom_us", "ccl/trk", "mom/trk", "rms_trk", "rms_ccl", "rms_mom", "prec_x");
    for (const int spots : {64, 128}) {
        const double track = rep.cpu("BM_Track", spots);
        const double detect = rep.cpu("BM_Detect", spots);
        const double ccl = rep.cpu("BM_OpenCvCcl", spots);
        const double mom = rep.cpu("BM_OpenCvCclMoments", spots);
        if (track <= 0 && detect <= 0 && ccl <= 0 && mom <= 0) continue;
        const Workload& w = workload(spots);
        const double best_baseline_rms = std::min(w.rms_ccl_px, w.rms_moments_px);
        const double precision_ratio = w.rms_track_px > 0 ? best_baseline_rms / w.rms_track_px : 0.0;
        std::printf("%6d %9.1f %9.1f %9.1f %10.1f %9.1f %9.1f %8.4f %8.4f %8.4f %7.1f\n", spots, track,
                    detect, ccl, mom, track > 0 ? ccl / track : 0.0, track > 0 ? mom / track : 0.0,
                    w.rms_track_px, w.rms_ccl_px, w.rms_moments_px, precision_ratio);
        std::printf("       (real time: track %.1f us, detect %.1f us, ccl %.1f us, ccl+moments %.1f us)\n",
                    rep.real("BM_Track", spots), rep.real("BM_Detect", spots),
                    rep.real("BM_OpenCvCcl", spots), rep.real("BM_OpenCvCclMoments", spots));
        if (spots == 64 && track > 0 && ccl > 0) {
            std::printf("  target: tracking >= 20x faster than the baseline (ccl):  %6.1fx    %s\n",
                        ccl / track, verdict(ccl / track >= 20.0));
            std::printf("  target: tracking <= 50 us per frame for 64 spots:        %6.1f us  %s\n", track,
                        verdict(track <= 50.0));
        }
        if (detect > 0) {
            std::printf("  target: detection <= 2 ms per frame (%3d spots):         %6.2f ms  %s\n", spots,
                        detect / 1000, verdict(detect <= 2000.0));
        }
        std::printf("  target: precision >= 3x better than the best baseline:   %6.1fx    %s\n",
                    precision_ratio, verdict(precision_ratio >= 3.0));
        std::printf("  (untimed) ccl+moments rms at other thresholds:");
        for (std::size_t i = 0; i < w.sweep_rms_px.size(); ++i) {
            std::printf("  %.0f DN %.4f px (%zu missed)", kThresholdSweepDn[i], w.sweep_rms_px[i],
                        w.sweep_missed[i]);
        }
        std::printf("\n");
    }
}

}  // namespace

int main(int argc, char** argv) {
    // "On one core": OpenCV would otherwise spread threshold and labelling
    // over every core, the tracker runs on one.
    cv::setNumThreads(1);
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    SummaryReporter reporter;
    benchmark::RunSpecifiedBenchmarks(&reporter);
    print_summary(reporter);
    benchmark::Shutdown();
    return 0;
}
