// The tracking session (docs/firmware.md "Tracking session"): the coaxial
// light strobes in step with the camera's exposures, every frame goes
// through the tracker, and its CentroidFrame is both streamed over HID and
// recorded into the session, so a slow or absent host loses nothing.
//
// The strobe: the light controller fires one pulse of the configured width on
// each rising edge of the STROBE line. The camera free-runs, so the loop
// predicts the next exposure from the frames it has seen (StrobeScheduler) and
// raises the line just before it — on the lines thread (SafetyLines), so a
// long control-loop turn cannot leave a frame dark.

#include <algorithm>
#include <cmath>

#include "daemon/common/log.hpp"
#include "daemon/core/daemon.hpp"
#include "daemon/state/light_limits.hpp"

namespace emask::firmware::daemon {

namespace hid = protocol::hid;
namespace modbus = protocol::modbus;
using drivers::GpioRole;
using drivers::monotonic_now_us;
using drivers::MonotonicUs;

namespace {

constexpr MonotonicUs kSecond = 1'000'000U;
// Margin kept between the end of the light pulse and the end of the
// exposure, for the jitter of the predicted exposure start.
constexpr std::uint32_t kStrobeMarginUs = 200;

}  // namespace

void Daemon::begin_tracking_lights() {
    const MonotonicUs now = monotonic_now_us();
    const std::uint32_t period_us = 1'000'000U / track_args_.frame_rate_hz;
    const std::uint32_t exposure = track_args_.exposure_us;

    TrackingPipelineConfig config;
    config.tracker.max_spots = kMaxTrackedSpots;
    // The host's expected spot diameter sets the tracker's first guess of
    // the spot width (a Gaussian's FWHM is 2.355 sigma); the tracker then
    // measures every spot's own size.
    const double diameter_px = track_args_.spot_size_q4_px / 16.0;
    config.tracker.initial_spot_sigma_px = std::clamp(diameter_px / 2.355, 0.8, 8.0);
    config.max_width_px = config_.camera.tracking_camera.width_px;
    config.max_height_px = config_.camera.tracking_camera.height_px;
    tracking_ = std::make_unique<TrackingPipeline>(config);
    latency_.reset();

    if (!storage_->begin_session(hid::SessionKind::kTrack, session_metadata(hid::SessionKind::kTrack))) {
        log_error("tracking_refused", {{"why", "storage queue full"}});
        tracking_.reset();
        return;
    }
    session_open_ = true;
    active_session_ = 0;
    const std::span<const tracker::Seed> seeds = track_args_.seed_mode == hid::SeedMode::kListed
                                                     ? std::span<const tracker::Seed>(seeds_)
                                                     : std::span<const tracker::Seed>();
    const std::string error = tracking_->begin(track_args_, seeds, *storage_);
    if (!error.empty()) {
        log_error("tracking_refused", {{"why", error}});
        (void)storage_->abandon("bad seeds: " + error, session_metadata(hid::SessionKind::kTrack));
        tracking_.reset();
        return;
    }

    // The coaxial light strobes: width within the exposure (less a margin for
    // the prediction's jitter) and within the duty limit.
    modbus::ChannelSettings wanted = host_light_[modbus::index_of(modbus::LightChannel::kCoax)];
    wanted.enabled = true;
    if (wanted.intensity_permille == 0) wanted.intensity_permille = 600;
    wanted.strobe_mode = modbus::StrobeMode::kTriggeredPulse;
    const std::uint32_t width = exposure > 2 * kStrobeMarginUs ? exposure - kStrobeMarginUs : exposure;
    if (wanted.strobe_width_us == 0 || wanted.strobe_width_us > width) wanted.strobe_width_us = width;
    const LimitedLight light =
        limit_settings(modbus::LightChannel::kCoax, wanted, config_.limits, period_us, exposure);
    if (light.limited) log_notice("light_limited", {{"note", light.note}});
    auto ticket = light_->apply(modbus::LightChannel::kCoax, light.settings);
    if (!ticket) {
        (void)storage_->abandon("light request queue full", session_metadata(hid::SessionKind::kTrack));
        tracking_.reset();
        return;
    }
    light_ticket_ = *ticket;
    light_ticket_done_ = false;
    strobe_width_us_ = light.settings.strobe_width_us;
    track_started_us_ = now;
    phase_deadline_us_ = now + 3 * kSecond;
    track_phase_ = TrackPhase::kLightUp;
    state_.begin(hid::DaemonState::kTracking, "start-tracking", now);
    log_info("tracking_begin",
             {{"frame_rate_hz", track_args_.frame_rate_hz},
              {"exposure_us", exposure},
              {"max_spots", track_args_.max_spots},
              {"seeds", track_args_.seed_mode == hid::SeedMode::kListed ? "listed" : "auto"},
              {"strobe_width_us", light.settings.strobe_width_us}});
}

void Daemon::service_tracking(MonotonicUs now) {
    if (track_phase_ != TrackPhase::kLightUp) return;
    if (!light_ticket_done_) {
        if (now > phase_deadline_us_) fault(hid::fault::kLightTimeout, "coax light: no answer within 3 s");
        return;
    }
    if (!light_ticket_error_.empty()) {
        fault(hid::fault::kLightFault, "coax light: " + light_ticket_error_);
        return;
    }
    lights_gpio(true);
    drivers::CameraConfig camera = tracking_camera_config(config_);
    camera.frame_duration_us = 1'000'000U / track_args_.frame_rate_hz;
    camera.exposure_us = track_args_.exposure_us;
    if (drivers::Status s = start_camera(camera, "tracking"); !s) {
        fault(hid::fault::kCameraFault, s.message());
        return;
    }
    lines_->strobe_start(1'000'000U / track_args_.frame_rate_hz, track_args_.exposure_us, strobe_width_us_);
    track_phase_ = TrackPhase::kRunning;
}

void Daemon::tracking_frame(const drivers::Frame& frame, MonotonicUs dequeued_us) {
    const drivers::FrameMeta& meta = frame.meta();
    const TrackingFrameResult r = tracking_->on_frame(frame.view(), meta, dequeued_us, *hid_, *storage_);
    if (r.seeded) log_info("tracking_seeded", {{"spots", r.spots}});
    lines_->strobe_frame(meta.sequence, meta.mid_exposure_us);
}

void Daemon::finish_tracking(bool complete, const std::string& reason) {
    if (track_phase_ == TrackPhase::kNone) return;
    const MonotonicUs now = monotonic_now_us();
    lines_->strobe_stop();
    stop_camera();
    lights_gpio(false);
    (void)light_->all_off();

    nlohmann::json meta = session_metadata(hid::SessionKind::kTrack);
    meta["complete"] = complete;
    if (!complete) meta["incomplete_reason"] = reason;
    meta["tracking"] = {{"frame_rate_hz", track_args_.frame_rate_hz},
                        {"exposure_us", track_args_.exposure_us},
                        {"spot_size_px", track_args_.spot_size_q4_px / 16.0},
                        {"seed_mode", track_args_.seed_mode == hid::SeedMode::kListed ? "listed" : "auto"},
                        {"max_spots", track_args_.max_spots},
                        {"strobe_pulses", lines_->strobe_pulses()},
                        {"strobe_late_edges", lines_->strobe_late_edges()}};
    if (tracking_) meta["tracker"] = tracking_->summary_json();
    meta["latency"] = latency_.to_json();
    const HidServiceStats hs = hid_->stats();
    meta["hid"] = {{"frames_posted", hs.frames_posted},
                   {"frames_refused", hs.frames_refused},
                   {"frame_reports_sent", hs.frame_reports_sent},
                   {"frame_reports_not_delivered", hs.frame_reports_not_delivered}};
    meta["timings"] = {{"started_us", track_started_us_},
                       {"ended_us", now},
                       {"duration_s", (now - track_started_us_) / 1e6}};
    if (last_estop_reaction_us_ >= 0 && !complete) meta["estop_reaction_us"] = last_estop_reaction_us_;
    // The storage thread writes `meta` as metadata.json, with every file's checksum.
    const bool posted = complete ? storage_->commit(meta) : storage_->abandon(reason, meta);
    if (!posted) log_error("storage", {{"error", "queue full at the end of tracking"}});
    const LatencySummary lat = latency_.summary();
    log_notice("tracking_end", {{"complete", complete},
                                {"reason", reason},
                                {"frames", tracking_ ? tracking_->counters().frames : 0ULL},
                                {"software_p99_us", lat.software.p99_us},
                                {"software_max_us", lat.software.max_us}});
    track_phase_ = TrackPhase::kNone;
    if (state_.state() == hid::DaemonState::kTracking) state_.end_activity(complete ? "stop" : reason, now);
}

}  // namespace emask::firmware::daemon
