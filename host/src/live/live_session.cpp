#include "live/live_session.hpp"

#include <pthread.h>
#include <sched.h>

#include <cstring>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <optional>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

#include "device/device_client.hpp"
#include "device/session_pull.hpp"
#include "emask/drivers/clock.hpp"
#include "emask/protocol/hid/capacity.hpp"
#include "live/latency_stats.hpp"
#include "live/live_recorder.hpp"
#include "live/live_summary.hpp"
#include "live/warp_stage.hpp"
#include "modelio/model_io.hpp"
#include "warp/kernels.hpp"

namespace emask::host::live {

namespace ph = protocol::hid;
using drivers::Expected;
using drivers::Status;
using drivers::StatusCode;

int exit_code_of(const Status& status) {
    switch (status.code()) {
        case StatusCode::kInvalidArgument: return 2;
        case StatusCode::kBadState: return 3;
        default: return 1;
    }
}

namespace {

// The warp.glb stays bounded: at most 30 frames per second of the stream and
// at most this many frames (2 minutes at 30 fps; a 10-minute 120 Hz run with
// --duration-s gets a stride that fits, without it the glb holds the first
// frames and tracks.csv holds them all).
constexpr std::uint64_t kGlbMaxFrames = 3600;
constexpr double kGlbMaxFps = 30;
constexpr std::size_t kRecorderSlots = 4096;  // 34 s at 120 Hz of recorder stall before a drop
constexpr std::int64_t kStatsEveryUs = 100000;

Status refused(const Status& s) { return Status(StatusCode::kBadState, s.message()); }

}  // namespace

struct LiveSession::Impl {
    LiveOptions options;
    std::optional<device::DeviceClient> client;
    std::unique_ptr<WarpStage> stage;
    std::unique_ptr<LiveRecorder> recorder;
    warp::WarpMap map;
    std::uint32_t session_id = 0;
    ph::Status start_status;
    std::int64_t started_us = 0;
    std::thread thread;

    std::atomic<bool> stop_requested{false};
    std::atomic<bool> running{true};
    std::atomic<bool> recording{true};
    mutable std::mutex error_mutex;
    std::string error;
    LiveOutcome outcome;
    bool waited = false;
    std::mutex wait_mutex;

    // Live thread state (no allocation per frame after warm-up).
    std::vector<render::TrackSample> samples;
    std::vector<SpotView> views;
    FeedStats stats;
    LatencyHistogram to_received;
    LatencyHistogram to_warped;
    std::array<std::int64_t, 1024> receive_ring{};
    std::size_t receive_count = 0;
    std::int64_t next_stats_us = 0;
    std::uint64_t frames = 0, gaps = 0, skipped = 0;
    std::uint64_t frames_before_spots = 0;
    std::int64_t first_exposure_us = 0, last_exposure_us = 0;
    std::uint64_t warped_count = 0, glb_pushed = 0;
    int glb_stride = 1;
    bool saw_tracking = false;
    std::string left_tracking;  // non-empty: the device ended tracking
    std::int64_t last_report_us = 0;

    std::mutex presented_mutex;
    std::vector<std::pair<std::uint32_t, std::int64_t>> presented;

    void set_error(const std::string& e) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (error.empty()) error = e;
    }
    void say(const std::string& line) const {
        if (options.verbose) std::cerr << "emask track: " << line << "\n";
    }
    void on_frame(const device::FrameView& v);
    void on_status(const device::ReceivedStatus& s);
    void update_stats(std::int64_t now_us);
    void run();
    LiveOutcome finish(const std::string& end_reason, int end_code, const std::string& end_message);
};

void LiveSession::Impl::update_stats(std::int64_t now_us) {
    std::size_t in_last_second = 0;
    const std::size_t n = std::min(receive_count, receive_ring.size());
    for (std::size_t i = 0; i < n; ++i)
        if (now_us - receive_ring[i] <= 1000000) ++in_last_second;
    stats.frame_rate_hz = static_cast<double>(in_last_second);
    stats.exposure_to_received = to_received.summary();
    stats.exposure_to_warped = to_warped.summary();
    stats.frames = frames;
    stats.frames_skipped = skipped;
    const device::DeviceClientCounters& c = client->counters();
    stats.frames_incomplete = c.frames_incomplete;
    stats.recording = recording;
}

void LiveSession::Impl::on_status(const device::ReceivedStatus& r) {
    const ph::Status& s = r.status;
    const char* state = ph::to_string(s.state);
    if (stats.device_state != state) stats.device_state = state;
    const std::string faults = device::fault_names(s.fault_bits);  // short: SSO, or once per change
    if (stats.faults != faults) stats.faults = faults;
    stats.device_dropped = s.dropped_frame_count - start_status.dropped_frame_count;
    stats.undelivered = s.undelivered_report_count - start_status.undelivered_report_count;
    if (s.state == ph::DaemonState::kTracking) {
        saw_tracking = true;
    } else if (saw_tracking && left_tracking.empty()) {
        left_tracking = std::string("the device left tracking (state ") + state + ", faults " + faults + ")";
    }
}

void LiveSession::Impl::on_frame(const device::FrameView& v) {
    ++frames;
    if (v.frames_skipped_before > 0) {
        ++gaps;
        skipped += v.frames_skipped_before;
    }
    const auto received_us = static_cast<std::int64_t>(v.received_us);
    const auto exposure_us = static_cast<std::int64_t>(v.header.timestamp_us);
    if (frames == 1) first_exposure_us = exposure_us;
    last_exposure_us = exposure_us;
    receive_ring[receive_count++ % receive_ring.size()] = received_us;
    samples.clear();
    views.clear();
    for (const ph::SpotRecord& r : v.spots) {
        render::TrackSample t;
        t.id = r.id;
        t.x_px = ph::q10_to_px(r.x_q10_px);
        t.y_px = ph::q10_to_px(r.y_q10_px);
        t.state = track_state_of(static_cast<std::uint8_t>(r.state));
        t.intensity = static_cast<double>(r.intensity_dn);
        samples.push_back(t);
        views.push_back(SpotView{r.id, static_cast<float>(t.x_px), static_cast<float>(t.y_px),
                                 static_cast<std::uint8_t>(r.state), r.merged, r.near_edge});
    }
    to_received.add(static_cast<double>(received_us - exposure_us));
    if (received_us >= next_stats_us) {
        update_stats(received_us);
        next_stats_us = received_us + kStatsEveryUs;
    }
    WarpFrame w;
    w.frame_seq = v.header.frame_seq;
    w.mid_exposure_us = exposure_us;
    w.camera_width_px = v.header.width_px;
    w.camera_height_px = v.header.height_px;
    w.frames_elapsed = 1 + static_cast<int>(std::min<std::uint32_t>(v.frames_skipped_before, 1U << 20));
    w.spots = samples;
    w.views = views;
    w.stats = &stats;
    const WarpStepResult result = stage->step(w);
    if (result == WarpStepResult::kFailed) {
        set_error(stage->error());
        stop_requested = true;
        return;
    }
    const std::int64_t warped_us = stage->last_warped_us();
    to_warped.add(static_cast<double>(warped_us - exposure_us));
    if (!stage->started()) ++frames_before_spots;
    if (!stage->started() || !recording) return;
    if (FrameRecord* rec = recorder->claim()) {
        rec->frame_seq = v.header.frame_seq;
        rec->stream_frame = stage->last_frame();
        rec->mid_exposure_us = exposure_us;
        rec->received_us = received_us;
        rec->warped_us = warped_us;
        rec->spots.insert(rec->spots.end(), samples.begin(), samples.end());
        recorder->commit();
    }
    if (result != WarpStepResult::kWarped) return;
    const std::uint64_t k = warped_count++;
    const bool to_glb = k % static_cast<std::uint64_t>(glb_stride) == 0 && glb_pushed < kGlbMaxFrames;
    const bool to_png = options.save_every > 0 && k % static_cast<std::uint64_t>(options.save_every) == 0;
    if (to_glb) ++glb_pushed;
    if (to_glb || to_png) recorder->push_mesh(stage->mesh(), stage->last_frame(), to_glb, to_png);
}

void LiveSession::Impl::run() {
    if (options.realtime_priority > 0) {
        sched_param p{};
        p.sched_priority = options.realtime_priority;
        const int err = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &p);
        if (err != 0)
            say("realtime priority " + std::to_string(options.realtime_priority) + " refused (" +
                std::strerror(err) + "): the live thread runs with the normal scheduler");
    }
    last_report_us = static_cast<std::int64_t>(drivers::monotonic_now_us());
    const auto end_us = options.duration_s > 0
                            ? started_us + static_cast<std::int64_t>(std::llround(options.duration_s * 1e6))
                            : std::numeric_limits<std::int64_t>::max();
    std::string reason;
    int code = 0;
    std::string message;
    for (;;) {
        const bool got = client->pump_one(20);
        const auto now = static_cast<std::int64_t>(drivers::monotonic_now_us());
        if (got) last_report_us = now;
        if (stop_requested) {
            const std::lock_guard<std::mutex> lock(error_mutex);
            if (!error.empty()) {
                reason = "the warp failed";
                code = 2;
                message = error;
            } else {
                reason = "stopped";
            }
            break;
        }
        if (now >= end_us) {
            reason = "duration";
            break;
        }
        if (!left_tracking.empty()) {
            reason = left_tracking;
            code = 4;
            message = left_tracking;
            break;
        }
        if (now - last_report_us >
            std::chrono::duration_cast<std::chrono::microseconds>(options.link_lost_after).count()) {
            reason = "link lost";
            code = 1;
            message = "no report from " + options.device_url + " for " +
                      std::to_string(options.link_lost_after.count() / 1000) +
                      " s: the link is lost (the appliance keeps its session " + std::to_string(session_id) +
                      ": pull it later with `emask sessions pull " + std::to_string(session_id) + "`)";
            break;
        }
    }
    outcome = finish(reason, code, message);
    running = false;
}

LiveOutcome LiveSession::Impl::finish(const std::string& end_reason, int end_code,
                                      const std::string& end_message) {
    LiveOutcome out;
    out.end_reason = end_reason;
    out.exit_code = end_code;
    out.message = end_message;
    const auto stopped_us = static_cast<std::int64_t>(drivers::monotonic_now_us());
    const bool link_ok = end_reason != "link lost";
    if (link_ok) {
        // Stop even when the device already left tracking (harmless in Idle or Fault).
        device::CommandPolicy policy;
        auto r = client->command(ph::Stop{}, policy);
        if (!r && out.exit_code == 0) {
            out.exit_code = 1;
            out.message = "stop: " + r.status().message();
        }
        (void)client->wait_status(
            [](const ph::Status& s) {
                return s.state == ph::DaemonState::kIdle || s.state == ph::DaemonState::kFault ||
                       s.state == ph::DaemonState::kEstop;
            },
            std::chrono::seconds(5));
    }
    say("stopped (" + end_reason + ") after " + std::to_string(frames) + " frames");
    if (Status s = recorder->finish(); !s && out.exit_code == 0) {
        out.exit_code = 1;
        out.message = s.message();
    }
    const std::filesystem::path out_dir(options.out_dir);
    if (stage->has_neutral()) {
        const warp::WarpMap resolved =
            warp::explicit_map(stage->map(), stage->kernels(), stage->reference_radius_mm());
        if (auto e = warp::write_map((out_dir / "map-resolved.toml").string(), resolved);
            e && out.exit_code == 0) {
            out.exit_code = 1;
            out.message = e->message();
        }
    }
    {
        const std::lock_guard<std::mutex> lock(presented_mutex);
        if (!presented.empty()) {
            const std::string path = (out_dir / "presented.csv").string();
            if (std::FILE* f = std::fopen(path.c_str(), "w")) {
                std::fprintf(f, "frame_seq,presented_us\n");
                for (const auto& p : presented)
                    std::fprintf(f, "%u,%lld\n", static_cast<unsigned>(p.first),
                                 static_cast<long long>(p.second));
                std::fclose(f);
            }
        }
    }

    LiveSummary summary;
    summary.frames = frames;
    summary.frames_recorded = recorder->counts().frames_recorded;
    summary.frames_before_spots = frames_before_spots;
    summary.frames_skipped = skipped;
    summary.frame_seq_gaps = gaps;
    summary.frames_incomplete = client->counters().frames_incomplete;
    if (const auto& last = client->last_status()) {
        summary.device_dropped = last->dropped_frame_count - start_status.dropped_frame_count;
        summary.undelivered = last->undelivered_report_count - start_status.undelivered_report_count;
    }
    if (frames > 1 && last_exposure_us > first_exposure_us)
        summary.rate_hz = static_cast<double>(frames - 1 + skipped) * 1e6 /
                          static_cast<double>(last_exposure_us - first_exposure_us);
    summary.duration_s = static_cast<double>(stopped_us - started_us) / 1e6;
    summary.spots_max = stage->spots_max();
    summary.session_id = session_id;
    summary.device = options.device_url;
    RecorderLatencies& lat = recorder->latencies();
    summary.exposure_to_received = summarize_latencies(lat.exposure_to_received_us);
    summary.exposure_to_warped = summarize_latencies(lat.exposure_to_warped_us);
    summary.received_to_warped = summarize_latencies(lat.received_to_warped_us);

    if (link_ok) {
        say("pulling session " + std::to_string(session_id) + " into " + (out_dir / "session").string());
        auto pulled = device::pull_session(*client, session_id, (out_dir / "session").string());
        if (!pulled) {
            if (out.exit_code == 0) {
                out.exit_code = 1;
                out.message =
                    "pulling session " + std::to_string(session_id) + ": " + pulled.status().message();
            }
        } else {
            summary.session_complete = pulled->complete;
            if (!pulled->complete && out.exit_code == 0) {
                out.exit_code = 4;
                out.message = "session " + std::to_string(session_id) + " ended incomplete (" +
                              (pulled->incomplete_reason.empty() ? end_reason : pulled->incomplete_reason) +
                              "); its data was pulled into " + (out_dir / "session").string();
            }
        }
    }
    out.summary_path = (out_dir / "live-summary.json").string();
    if (Status s = write_summary(out.summary_path, summary); !s && out.exit_code == 0) {
        out.exit_code = 1;
        out.message = s.message();
    }
    const RecorderCounts counts = recorder->counts();
    if (counts.frames_dropped > 0 || counts.glb_dropped > 0 || counts.png_dropped > 0)
        say("the recorder could not keep up: " + std::to_string(counts.frames_dropped) + " frame rows, " +
            std::to_string(counts.glb_dropped) + " glb frames, " + std::to_string(counts.png_dropped) +
            " PNGs dropped (the device session has every frame)");
    if (out.exit_code != 0) set_error(out.message);
    return out;
}

Expected<std::unique_ptr<LiveSession>> LiveSession::start(const LiveOptions& o) {
    if (o.rate_hz < 1 || o.rate_hz > 1000)
        return Status(StatusCode::kInvalidArgument,
                      "--rate-hz needs 1..1000, got " + std::to_string(o.rate_hz));
    if (o.exposure_us < 1 || static_cast<double>(o.exposure_us) >= 1e6 / o.rate_hz)
        return Status(StatusCode::kInvalidArgument, "--exposure-us needs 1 <= E < the frame period (" +
                                                        std::to_string(1000000 / o.rate_hz) + " us), got " +
                                                        std::to_string(o.exposure_us));
    if (!(o.spot_size_px > 0) || o.spot_size_px * 16 > 65535)
        return Status(StatusCode::kInvalidArgument, "--spot-size-px needs 0 < P < 4096");
    if (o.seeds.empty() && (o.auto_count < 1 || o.auto_count > 65535))
        return Status(StatusCode::kInvalidArgument,
                      "--auto N needs 1 <= N <= 65535, got " + std::to_string(o.auto_count));
    if (o.save_every < 0)
        return Status(StatusCode::kInvalidArgument,
                      "--save-every K needs K >= 0, got " + std::to_string(o.save_every));
    if (!(o.duration_s >= 0) || !std::isfinite(o.duration_s))
        return Status(StatusCode::kInvalidArgument, "--duration-s needs S >= 0");
    if (o.out_dir.empty())
        return Status(StatusCode::kInvalidArgument, "--out is required (the output directory)");

    auto impl = std::make_unique<Impl>();
    impl->options = o;
    impl->recording = o.recording;
    auto model = model::load_model(o.model_path, o.texture_path);
    if (!model) return Status(StatusCode::kInvalidArgument, model.error().message());
    if (model->range.empty())
        return Status(StatusCode::kInvalidArgument, o.model_path + ": the range map is empty");
    auto map = warp::read_map(o.map_path);
    if (!map) return Status(StatusCode::kInvalidArgument, map.error().message());
    // The lost-spot time constants are seconds: at the live rate.
    map->fps = o.rate_hz;
    if (o.seeds.size() > 65535)
        return Status(StatusCode::kInvalidArgument, o.seeds_name + ": more than 65535 seeds");
    std::error_code ec;
    std::filesystem::create_directories(o.out_dir, ec);
    if (ec || !std::filesystem::is_directory(o.out_dir))
        return Status(StatusCode::kIo, "cannot create the output directory '" + o.out_dir + "'");

    auto client = device::DeviceClient::connect(o.device_url, o.connect_timeout);
    if (!client) return client.status();
    impl->client.emplace(std::move(*client));
    device::DeviceClient& c = *impl->client;
    auto info = c.info();
    if (!info)
        return info.status().code() == StatusCode::kUnsupported ? refused(info.status()) : info.status();
    auto status = c.status();
    if (!status) return status.status();
    if (status->state != ph::DaemonState::kIdle)
        return Status(StatusCode::kBadState, std::string("the appliance is ") + ph::to_string(status->state) +
                                                 " (faults " + device::fault_names(status->fault_bits) +
                                                 "), not idle: `emask stop` / `emask clear-fault` first");
    impl->start_status = *status;

    ph::StartTracking t;
    t.frame_rate_hz = static_cast<std::uint16_t>(o.rate_hz);
    t.exposure_us = o.exposure_us;
    t.spot_size_q4_px = static_cast<std::uint16_t>(std::max(1L, std::lround(o.spot_size_px * 16)));
    if (!o.seeds.empty()) {
        const std::size_t per = ph::seeds_per_command(info->report_size);
        const std::size_t total = o.seeds.size();
        for (std::size_t first = 0; first < total; first += per) {
            ph::SetSpots s;
            s.first_index = static_cast<std::uint16_t>(first);
            s.total = static_cast<std::uint16_t>(total);
            s.count = static_cast<std::uint8_t>(std::min(per, total - first));
            for (std::size_t i = 0; i < s.count; ++i) {
                const LiveOptions::Seed& seed = o.seeds[first + i];
                auto x = ph::px_to_q10(seed.x_px, "x");
                auto y = ph::px_to_q10(seed.y_px, "y");
                if (!x || !y || seed.id > 65535)
                    return Status(
                        StatusCode::kInvalidArgument,
                        o.seeds_name + " line " +
                            std::to_string(first + i < o.seed_lines.size() ? o.seed_lines[first + i] : 0) +
                            ": the seed does not fit the wire format (id <= 65535, |x|,|y| < 8192 px)");
                s.seeds[i] = ph::SeedSpot{static_cast<std::uint16_t>(seed.id), *x, *y};
            }
            auto r = c.command_ok(s);
            if (!r)
                return r.status().code() == StatusCode::kTimeout ||
                               r.status().code() == StatusCode::kDisconnected
                           ? r.status()
                           : refused(r.status());
        }
        t.seed_mode = ph::SeedMode::kListed;
        t.max_spots = static_cast<std::uint16_t>(total);
    } else {
        t.seed_mode = ph::SeedMode::kAuto;
        t.max_spots = static_cast<std::uint16_t>(o.auto_count);
    }
    const std::size_t spots_capacity = std::max<std::size_t>(t.max_spots, 64);
    impl->samples.reserve(std::max<std::size_t>(spots_capacity, ph::max_spots_per_frame(info->report_size)));
    impl->views.reserve(impl->samples.capacity());
    try {
        impl->stage = std::make_unique<WarpStage>(std::move(*model), std::move(*map), o.map_path,
                                                  impl->samples.capacity());
    } catch (const std::exception& e) {
        return Status(StatusCode::kInvalidArgument, o.model_path + ": " + e.what());
    }
    auto recorder = LiveRecorder::open(o.out_dir, kRecorderSlots, spots_capacity);
    if (!recorder) return recorder.status();
    impl->recorder = std::move(*recorder);
    // glb stride: ≤ 30 fps, and ≤ kGlbMaxFrames over a known duration.
    int stride = static_cast<int>(std::ceil(o.rate_hz / kGlbMaxFps));
    if (o.duration_s > 0)
        stride = std::max(stride, static_cast<int>(std::ceil(o.rate_hz * o.duration_s / kGlbMaxFrames)));
    impl->glb_stride = std::max(1, stride);
    impl->recorder->configure_meshes(impl->stage->texture(),
                                     static_cast<double>(o.rate_hz) / impl->glb_stride, o.save_every);
    // Frames that arrive while start-tracking is answered are handled too.
    Impl* p = impl.get();
    c.on_frame([p](const device::FrameView& v) { p->on_frame(v); });
    c.on_status([p](const device::ReceivedStatus& st) { p->on_status(st); });
    c.keep_status_history(false);
    impl->started_us = static_cast<std::int64_t>(drivers::monotonic_now_us());
    auto reply = c.command_ok(t);
    if (!reply)
        return reply.status().code() == StatusCode::kTimeout ||
                       reply.status().code() == StatusCode::kDisconnected
                   ? reply.status()
                   : refused(reply.status());
    if (reply->result == ph::ResultCode::kLimited)
        impl->say("the appliance limited start-tracking (it tracks at most " +
                  std::to_string(info->max_spots) + " spots; asked for " + std::to_string(t.max_spots) + ")");
    auto running = c.wait_status(
        [](const ph::Status& s) { return s.state == ph::DaemonState::kTracking && s.session_id != 0; },
        std::chrono::seconds(5));
    if (!running) {
        (void)c.command(ph::Stop{});  // in case it did start
        return Status(running.status().code(),
                      "waiting for tracking to start: " + running.status().message());
    }
    impl->session_id = running->session_id;
    impl->say("tracking at " + std::to_string(o.rate_hz) + " Hz, session " +
              std::to_string(impl->session_id));

    impl->stats.source = o.device_url;
    impl->thread = std::thread([p] { p->run(); });
    return std::unique_ptr<LiveSession>(new LiveSession(std::move(impl)));
}

LiveSession::LiveSession(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

LiveSession::~LiveSession() {
    stop();
    (void)wait();
}

LiveOutcome LiveSession::wait() {
    const std::lock_guard<std::mutex> lock(impl_->wait_mutex);
    if (!impl_->waited) {
        if (impl_->thread.joinable()) impl_->thread.join();
        impl_->waited = true;
    }
    return impl_->outcome;
}

const cv::Mat& LiveSession::texture() const { return impl_->stage->texture(); }
bool LiveSession::latest(FeedSnapshot& out) { return impl_->stage->latest(out); }
void LiveSession::set_recording(bool on) { impl_->recording = on; }
void LiveSession::presented(std::uint32_t frame_seq, std::int64_t presented_us) {
    const std::lock_guard<std::mutex> lock(impl_->presented_mutex);
    impl_->presented.emplace_back(frame_seq, presented_us);
}
bool LiveSession::running() const { return impl_->running; }
std::string LiveSession::error() const {
    const std::lock_guard<std::mutex> lock(impl_->error_mutex);
    return impl_->error;
}
void LiveSession::stop() { impl_->stop_requested = true; }

}  // namespace emask::host::live
