// The host's live path per frame, 64 spots in 1024-byte reports: encode the
// CentroidFrame's parts → a fake in-memory HidEndpoint → DeviceClient::
// pump_one (decode, reassembly) → FrameView → the warp stage (SpotDriver,
// Warper::apply, snapshot publish), against the baselines in the same run:
//   BM_LiveDecodeOnly     encode + pump, the frame handler does nothing
//   BM_LiveWarpStage      the whole live step (what `emask track --live` runs)
//   BM_LiveDenseWarp      encode + pump + SpotDriver + Warper::apply_dense
//   BM_LiveSnapshotCopy   the snapshot hand-over alone (copy of the mesh)
// The model is warp_bench's 512×256 map with 64 kernels (8 × 8 over the face).
// Figures: docs/host-live.md.
#include <cmath>
#include <deque>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <benchmark/benchmark.h>

#include "device/device_client.hpp"
#include "live/snapshot_buffer.hpp"
#include "live/warp_stage.hpp"
#include "model/head_model.hpp"
#include "warp/spot_driver.hpp"
#include "warp/warper.hpp"

namespace {

namespace ph = emask::protocol::hid;
namespace live = emask::host::live;
namespace warp = emask::host::warp;
using emask::drivers::Expected;
using emask::drivers::Status;
using emask::drivers::StatusCode;

constexpr int kSpots = 64;
constexpr auto kSize = ph::ReportSize::kHighSpeed;  // 1024-byte reports

emask::host::model::HeadModel head() {
    emask::host::model::HeadModel m;
    const int rows = 256, columns = 512;
    m.range = emask::host::formats::RangeMap::make(rows, columns, 150.0, 1.2);
    for (int i = 0; i < rows; ++i)
        for (int c = 0; c < columns; ++c) {
            const double theta = 2.0 * std::numbers::pi * c / columns;
            m.range.radius_mm[m.range.index(i, c)] =
                static_cast<float>(85.0 + 10.0 * std::cos(theta) + 3.0 * std::sin(i / 20.0));
            m.range.matte[m.range.index(i, c)] = 1;
        }
    m.texture = cv::Mat(256, 2048, CV_8UC3, cv::Scalar(90, 120, 160));
    return m;
}

// 8 × 8 spots over the face (θ −50°..50°, Y −40..60 mm), 14 mm kernels,
// image px 40 apart on a 1456 × 1088 frame.
warp::WarpMap face_map() {
    warp::WarpMap map;
    map.fps = 120;
    map.reference_radius_mm = 90;
    for (int a = 0; a < 8; ++a)
        for (int b = 0; b < 8; ++b) {
            warp::SpotSpec s;
            s.id = static_cast<std::uint32_t>(a * 8 + b);
            s.theta_deg = -50.0 + a * 100.0 / 7;
            s.y_mm = 60.0 - b * 100.0 / 7;
            s.radius_mm = 14.0;
            s.gain = cv::Matx22d(0.3, 0, 0, -0.3);
            map.spots.push_back(s);
        }
    return map;
}

// The spots of frame `seq`: the grid, every spot moving a few px.
void spots_for(std::uint32_t seq, std::vector<ph::SpotRecord>& out) {
    out.resize(kSpots);
    for (int k = 0; k < kSpots; ++k) {
        const double p = 0.15 * seq + 0.7 * k;
        ph::SpotRecord& r = out[static_cast<std::size_t>(k)];
        r.id = static_cast<std::uint16_t>(k);
        r.state = ph::SpotState::kTracked;
        r.rms_radius_q4_px = 40;
        r.intensity_dn = 5000;
        r.x_q10_px = static_cast<std::int32_t>((588 + 40 * (k / 8) + 8 * std::sin(p)) * 1024);
        r.y_q10_px = static_cast<std::int32_t>((404 + 40 * (k % 8) + 8 * std::cos(1.3 * p)) * 1024);
    }
}

// A host-side endpoint whose device is this process: reports queued by
// deliver_frame() come out of receive() in order.
class FakeEndpoint : public emask::drivers::HidEndpoint {
public:
    const std::string& url() const noexcept override { return url_; }
    emask::drivers::HidSide side() const noexcept override { return emask::drivers::HidSide::kHost; }
    ph::ReportSize report_size() const noexcept override { return kSize; }
    Status send(std::span<const std::uint8_t>, std::int32_t) override { return Status::ok(); }
    Expected<std::size_t> receive(std::span<std::uint8_t> buffer, std::int32_t) override {
        if (queued_ == 0) return Status(StatusCode::kTimeout, "nothing queued");
        const std::size_t n = report_bytes();
        std::copy_n(reports_[next_].begin(), n, buffer.begin());
        next_ = (next_ + 1) % reports_.size();
        --queued_;
        return n;
    }
    int fd() const noexcept override { return -1; }
    emask::drivers::HidLinkState state() const noexcept override { return emask::drivers::HidLinkState::kUp; }
    Status reopen() override { return Status::ok(); }
    emask::drivers::HidEndpointStats stats() const noexcept override { return {}; }

    // The "device": encodes every part of frame seq into the queue.
    void deliver_frame(std::uint32_t seq, std::vector<ph::SpotRecord>& spots) {
        spots_for(seq, spots);
        ph::FrameHeader h;
        h.frame_seq = seq;
        h.timestamp_us = 1000000ULL + seq * 8333ULL;
        h.exposure_us = 2000;
        h.width_px = 1456;
        h.height_px = 1088;
        const std::size_t parts = ph::reports_per_frame(spots.size(), kSize);
        for (std::size_t p = 0; p < parts; ++p) {
            auto part = ph::make_frame_part(h, spots, p, kSize);
            if (!part) throw std::runtime_error("make_frame_part failed");
            const std::size_t slot = (next_ + queued_) % reports_.size();
            if (!ph::encode(*part, std::span<std::uint8_t>(reports_[slot].data(), report_bytes())))
                throw std::runtime_error("encode failed");
            ++queued_;
        }
    }

private:
    std::string url_ = "fake:bench";
    std::vector<std::vector<std::uint8_t>> reports_ =
        std::vector<std::vector<std::uint8_t>>(8, std::vector<std::uint8_t>(1024, 0));
    std::size_t next_ = 0;
    std::size_t queued_ = 0;
};

struct Rig {
    FakeEndpoint* endpoint = nullptr;
    emask::host::device::DeviceClient client;
    std::vector<ph::SpotRecord> spots;
    std::uint32_t seq = 0;
    std::uint64_t frames = 0;

    static Rig make() {
        auto e = std::make_unique<FakeEndpoint>();
        FakeEndpoint* raw = e.get();
        return Rig{raw, emask::host::device::DeviceClient::adopt(std::move(e)), {}, 0, 0};
    }
    // One frame through the link: encode, then pump until it is presented.
    void one_frame() {
        endpoint->deliver_frame(seq++, spots);
        const std::uint64_t before = frames;
        while (frames == before)
            if (!client.pump_one(0)) throw std::runtime_error("the frame did not come through");
    }
};

void to_samples(const emask::host::device::FrameView& v, std::vector<emask::host::render::TrackSample>& out) {
    out.clear();
    for (const ph::SpotRecord& r : v.spots) {
        emask::host::render::TrackSample t;
        t.id = r.id;
        t.x_px = ph::q10_to_px(r.x_q10_px);
        t.y_px = ph::q10_to_px(r.y_q10_px);
        t.state = live::track_state_of(static_cast<std::uint8_t>(r.state));
        out.push_back(t);
    }
}

void BM_LiveDecodeOnly(benchmark::State& state) {
    Rig rig = Rig::make();
    rig.client.on_frame([&](const emask::host::device::FrameView& v) {
        benchmark::DoNotOptimize(v.spots.data());
        ++rig.frames;
    });
    for (auto _ : state) rig.one_frame();
    state.SetItemsProcessed(static_cast<std::int64_t>(rig.frames));
}
BENCHMARK(BM_LiveDecodeOnly)->Unit(benchmark::kMicrosecond);

void BM_LiveWarpStage(benchmark::State& state) {
    Rig rig = Rig::make();
    live::WarpStage stage(head(), face_map(), "bench-map", kSpots);
    std::vector<emask::host::render::TrackSample> samples;
    samples.reserve(kSpots);
    rig.client.on_frame([&](const emask::host::device::FrameView& v) {
        to_samples(v, samples);
        live::WarpFrame w;
        w.frame_seq = v.header.frame_seq;
        w.mid_exposure_us = static_cast<std::int64_t>(v.header.timestamp_us);
        w.frames_elapsed = 1 + static_cast<int>(v.frames_skipped_before);
        w.spots = samples;
        stage.step(w);
        ++rig.frames;
    });
    for (int i = 0; i < 4; ++i) rig.one_frame();  // neutral frame + every snapshot slot warm
    for (auto _ : state) rig.one_frame();
    state.SetItemsProcessed(static_cast<std::int64_t>(rig.frames));
}
BENCHMARK(BM_LiveWarpStage)->Unit(benchmark::kMicrosecond);

void BM_LiveDenseWarp(benchmark::State& state) {
    Rig rig = Rig::make();
    const auto model = head();
    const warp::WarpMap map = face_map();
    warp::NeutralPose neutral;  // the grid at seq 0
    std::vector<ph::SpotRecord> first;
    spots_for(0, first);
    for (const ph::SpotRecord& r : first) {
        neutral.ids.push_back(r.id);
        neutral.position_px.emplace_back(ph::q10_to_px(r.x_q10_px), ph::q10_to_px(r.y_q10_px));
    }
    auto kernels = warp::resolve_kernels(map, neutral, map.reference_radius_mm, "bench-map");
    if (!kernels) throw std::runtime_error(kernels.error().message());
    warp::Warper warper(model, *kernels, map.reference_radius_mm);
    warp::SpotDriver driver(*kernels, neutral, map.lost, map.fps);
    std::vector<cv::Vec2f> offsets(kernels->size());
    std::vector<emask::host::render::TrackSample> samples;
    samples.reserve(kSpots);
    rig.client.on_frame([&](const emask::host::device::FrameView& v) {
        to_samples(v, samples);
        driver.step(samples, 1, offsets);
        warper.apply_dense(offsets);
        ++rig.frames;
    });
    for (auto _ : state) rig.one_frame();
    state.SetItemsProcessed(static_cast<std::int64_t>(rig.frames));
}
BENCHMARK(BM_LiveDenseWarp)->Unit(benchmark::kMicrosecond);

void BM_LiveSnapshotCopy(benchmark::State& state) {
    live::WarpStage stage(head(), face_map(), "bench-map", kSpots);
    live::FeedSnapshot from;
    from.mesh = stage.mesh();
    from.spots.resize(kSpots);
    live::FeedSnapshot to;
    live::copy_snapshot(from, to);
    for (auto _ : state) {
        ++from.version;
        live::copy_snapshot(from, to);
        benchmark::DoNotOptimize(to.mesh.position_mm.data());
    }
}
BENCHMARK(BM_LiveSnapshotCopy)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
