// The cost of emaskd's frame paths on rendered 1456 x 1088 8-bit frames (the
// Raspberry Pi Global Shutter sensor), with their baseline in the same run:
//
//   BM_TrackerAlone          tracker.track() on 64 seeded spots: the baseline
//   BM_TrackingOnFrame       TrackingPipeline::on_frame() on the same frames,
//                            with sinks that only count: tracker + protocol
//                            records + CSV rows (the pipeline's own overhead
//                            is the difference)
//   BM_ScanOnFrame/W         ScanPipeline::on_frame() on a mono8 frame,
//                            slit band W px wide, 2048 columns per turn
//
// Frames: 8 pre-rendered, cycled; spots move on a periodic path, so the
// cycle has no jump (as tracker_bench). Real figures: a release build, see
// docs/firmware-pipeline.md.
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "daemon/pipeline/scan_pipeline.hpp"
#include "daemon/pipeline/tracking_pipeline.hpp"
#include "emask/test_support/scene.hpp"
#include "pipeline_fixtures.hpp"

namespace {

namespace ts = emask::test_support;
namespace et = emask::tracker;
namespace daemon = emask::firmware::daemon;
namespace drivers = emask::drivers;

constexpr int kWidth = 1456;
constexpr int kHeight = 1088;
constexpr int kFrames = 8;
constexpr int kSpots = 64;

struct Workload {
    std::vector<ts::Frame> frames;
    std::vector<et::Seed> seeds;
};

const Workload& workload() {
    static const Workload w = [] {
        ts::Scene s;
        s.width_px = kWidth;
        s.height_px = kHeight;
        s.frame_count = kFrames;
        s.seed = 0xDA3E;
        s.sensor = {8, 8.0, 3.0, 4.0, 255.0, true};
        s.background = {5.0, 0.004, 0.002};
        ts::Random rng(s.seed);
        const ts::SpotShape shape = ts::GaussianSpot{1.8};
        s.spots =
            ts::grid_of_spots(kSpots, kWidth, kHeight, 24, shape, ts::flux_for_peak(shape, 200.0), 4.0, rng);
        for (auto& spot : s.spots) {
            spot.trajectory.amplitude_x_px = 0.5;
            spot.trajectory.amplitude_y_px = 0.5;
            spot.trajectory.period_frames = kFrames;
            spot.trajectory.phase_x_rad = rng.uniform(0.0, 2.0 * std::numbers::pi);
        }
        Workload out;
        out.frames = ts::SceneRenderer(s).render_all();
        for (const ts::SpotTruth& t : out.frames[0].truth) out.seeds.push_back({t.id, t.x_px, t.y_px});
        return out;
    }();
    return w;
}

et::Gray8View gray(const ts::Frame& f) { return {f.data8(), f.width_px, f.height_px, f.stride_bytes}; }

drivers::FrameView frame_view(const ts::Frame& f) {
    drivers::FrameView v;
    v.format = drivers::PixelFormat::kMono8;
    v.width_px = static_cast<std::uint32_t>(f.width_px);
    v.height_px = static_cast<std::uint32_t>(f.height_px);
    v.plane_count = 1;
    v.planes[0] = {f.data8(), static_cast<std::uint32_t>(f.stride_bytes), f.pixels8.size()};
    return v;
}

et::TrackerConfig tracker_config() {
    et::TrackerConfig c;
    c.max_spots = 128;
    return c;
}

void BM_TrackerAlone(benchmark::State& state) {
    const Workload& w = workload();
    et::Tracker t(tracker_config());
    t.reserve(kWidth, kHeight);
    t.set_seeds(w.seeds);
    std::size_t i = 0;
    for (auto _ : state) {
        auto spots = t.track(gray(w.frames[i++ % kFrames]));
        benchmark::DoNotOptimize(spots.data());
    }
    state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_TrackerAlone)->Unit(benchmark::kMicrosecond);

void BM_TrackingOnFrame(benchmark::State& state) {
    const Workload& w = workload();
    daemon::TrackingPipelineConfig cfg;
    cfg.tracker = tracker_config();
    cfg.max_width_px = kWidth;
    cfg.max_height_px = kHeight;
    daemon::TrackingPipeline p(cfg);
    daemon::test::CountingFrameSink frames;
    daemon::test::CountingRecordSink records;
    emask::protocol::hid::StartTracking request;
    request.max_spots = 128;  // as the tracker alone: no rebuild
    if (!p.begin(request, w.seeds, records).empty()) state.SkipWithError("begin failed");
    std::vector<drivers::FrameView> views;
    for (const ts::Frame& f : w.frames) views.push_back(frame_view(f));
    drivers::FrameMeta meta;
    std::size_t i = 0;
    for (auto _ : state) {
        ++meta.sequence;
        const auto r = p.on_frame(views[i++ % kFrames], meta, 1, frames, records);
        benchmark::DoNotOptimize(r);
    }
    state.counters["spots"] = static_cast<double>(p.counters().spots);
    state.counters["csv_bytes_per_frame"] =
        static_cast<double>(records.bytes) / static_cast<double>(std::max<std::uint64_t>(frames.frames, 1));
    state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_TrackingOnFrame)->Unit(benchmark::kMicrosecond);

void BM_ScanOnFrame(benchmark::State& state) {
    const Workload& w = workload();
    daemon::ScanPipelineConfig cfg;
    cfg.geometry.columns_per_turn = 2048;
    cfg.geometry.width_px = kWidth;
    cfg.geometry.rows = kHeight;
    cfg.geometry.slit_x_px = kWidth / 2.0 - 0.3;
    cfg.geometry.slit_width_px = static_cast<std::uint32_t>(state.range(0));
    daemon::ScanPipeline p(cfg);
    if (!p.ok()) state.SkipWithError(p.geometry_error().c_str());
    p.begin();
    const drivers::FrameView view = frame_view(w.frames[0]);
    drivers::AngleAt angle;
    angle.error = drivers::AngleError::kOk;
    drivers::FrameMeta meta;
    const double step_deg = 360.0 / 2048 * 1.1;  // ~one column per frame, as a real scan
    for (auto _ : state) {
        angle.angle_deg += step_deg;
        ++meta.sequence;
        const auto r = p.on_frame(view, meta, angle);
        benchmark::DoNotOptimize(r);
        if (p.complete()) {
            state.PauseTiming();
            p.begin();
            angle.angle_deg = 0;
            state.ResumeTiming();
        }
    }
    state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_ScanOnFrame)->Arg(1)->Arg(5)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
