// The peripheral slit-scan session (docs/firmware.md "Scan session"):
// home if needed, photo light on (Modbus, then the GPIO power line), camera
// in scan mode, spin up, then every frame's slit goes into the assembler at
// the turntable angle interpolated at that frame's mid-exposure, until
// 360° + margin; ramp down, lights off, write the session.
#include <algorithm>
#include <cmath>

#include "daemon/common/log.hpp"
#include "daemon/core/daemon.hpp"
#include "daemon/state/light_limits.hpp"
#include "emask/protocol/crc32.hpp"

namespace emask::firmware::daemon {

namespace hid = protocol::hid;
namespace modbus = protocol::modbus;
using drivers::monotonic_now_us;
using drivers::MonotonicUs;

namespace {

constexpr MonotonicUs kSecond = 1'000'000U;
// How close to the whole turn the table must come back after a scan.
constexpr double kParkToleranceDeg = 0.5;

const char* to_string_phase(int phase) {
    static constexpr const char* kNames[] = {"none",    "enabling",  "homing",    "light-up", "camera-up",
                                             "ramp-up", "capturing", "ramp-down", "parking",  "writing"};
    return kNames[phase];
}

}  // namespace

drivers::Status Daemon::start_camera(const drivers::CameraConfig& wanted, const char* mode) {
    stop_camera();
    drivers::Camera* camera = camera_.get();
    if (std::string_view(mode) == "scan" && photo_camera_) camera = photo_camera_.get();
    drivers::CameraConfig config = wanted;
    auto validated = camera->validate(config);
    if (!validated) return validated.status();
    for (const std::string& note : validated->notes)
        log_notice("camera_adjusted", {{"mode", mode}, {"note", note}});
    if (drivers::Status s = camera->configure(config); !s) return s;
    if (drivers::Status s = camera->start(); !s) return s;
    active_camera_ = camera;
    last_frame_us_ = monotonic_now_us();
    log_info("camera_started", {{"mode", mode},
                                {"url", camera->url()},
                                {"width", camera->stream_format().width_px},
                                {"height", camera->stream_format().height_px},
                                {"format", drivers::to_string(camera->stream_format().format)},
                                {"frame_us", camera->active_config().frame_duration_us}});
    return {};
}

void Daemon::stop_camera() {
    if (active_camera_ == nullptr) return;
    (void)active_camera_->stop();
    active_camera_ = nullptr;
    last_frame_us_ = 0;
    state_.cause_gone(hid::fault::kCameraStall, monotonic_now_us());
}

void Daemon::begin_scan(const hid::StartScan& args, const char* why) {
    const MonotonicUs now = monotonic_now_us();
    scan_args_ = args;
    scan_speed_deg_per_s_ =
        std::min(args.spin_speed_mdeg_per_s / 1000.0, config_.limits.max_turntable_speed_deg_per_s);

    // The assembler is sized for this scan: the panorama, its mask and two
    // slits, allocated here, never per frame.
    const drivers::CameraConfig camera = scan_camera_config(config_);
    PanoramaGeometry geometry;
    geometry.columns_per_turn = args.columns;
    geometry.width_px = camera.width_px;
    geometry.rows = camera.height_px;
    geometry.format =
        camera.format == drivers::PixelFormat::kRgb888 ? SlitPixelFormat::kRgb888 : SlitPixelFormat::kMono8;
    geometry.slit_x_px = config_.calibration.slit_x_px;
    geometry.slit_width_px = static_cast<std::uint32_t>(std::lround(config_.calibration.slit_width_px));
    geometry.margin_deg = config_.calibration.scan_margin_deg;
    // A step of up to four frames' travel (three frames dropped in a row)
    // is still bridged; a longer one (a stalled stream) stays void in the
    // mask.
    const double frame_s = (camera.frame_duration_us > 0 ? camera.frame_duration_us : 16'667) / 1e6;
    const double columns_per_frame = scan_speed_deg_per_s_ * frame_s * args.columns / 360.0;
    geometry.max_gap_columns = std::max(3.0, 4.0 * columns_per_frame);
    geometry.direction = SpinDirection::kPositive;
    scan_ = std::make_unique<ScanPipeline>(ScanPipelineConfig{geometry, 16384});
    if (!scan_->ok()) {
        log_error("scan_refused", {{"why", scan_->geometry_error()}});
        scan_.reset();
        return;
    }
    if (!storage_->begin_session(hid::SessionKind::kScan, session_metadata(hid::SessionKind::kScan))) {
        log_error("scan_refused", {{"why", "storage queue full"}});
        scan_.reset();
        return;
    }
    session_open_ = true;
    active_session_ = 0;
    scan_started_us_ = now;
    scan_abort_reason_.clear();
    const bool home = (args.options & hid::scan_option::kHomeFirst) != 0 || !table_->status().homed;
    if (!table_->status().enabled) {
        // After an e-stop the drive was quick-stopped and is disabled; the
        // clear-fault brought the appliance back, so power the drive up
        // again before moving it.
        state_.begin(home ? hid::DaemonState::kHoming : hid::DaemonState::kScanning, why, now);
        scan_home_ = home;
        if (drivers::Status s = table_->enable(); !s) {
            fault(hid::fault::kDriveFault, "enabling: " + s.message());
            return;
        }
        scan_phase_ = ScanPhase::kEnabling;
        phase_deadline_us_ = now + 10 * kSecond;
    } else if (home) {
        state_.begin(hid::DaemonState::kHoming, why, now);
        if (drivers::Status s = table_->home(); !s) {
            fault(hid::fault::kDriveFault, "homing: " + s.message());
            return;
        }
        scan_phase_ = ScanPhase::kHoming;
        phase_deadline_us_ = now + 120 * kSecond;
    } else {
        state_.begin(hid::DaemonState::kScanning, why, now);
        scan_phase_ = ScanPhase::kLightUp;
        phase_deadline_us_ = 0;
    }
    log_info("scan_begin", {{"columns", args.columns},
                            {"speed_deg_per_s", scan_speed_deg_per_s_},
                            {"home", home},
                            {"max_gap_columns", geometry.max_gap_columns}});
}

void Daemon::service_scan(MonotonicUs now) {
    const drivers::TurntableStatus table = table_->status();
    switch (scan_phase_) {
        case ScanPhase::kNone:
        case ScanPhase::kCameraUp: return;
        case ScanPhase::kEnabling:
            if (table.enabled && table.activity == drivers::TurntableActivity::kIdle) {
                log_info("drive_enabled", {{"position_deg", table.position_deg}});
                if (scan_home_) {
                    if (drivers::Status s = table_->home(); !s) {
                        fault(hid::fault::kDriveFault, "homing: " + s.message());
                        return;
                    }
                    scan_phase_ = ScanPhase::kHoming;
                    phase_deadline_us_ = now + 120 * kSecond;
                } else {
                    scan_phase_ = ScanPhase::kLightUp;
                    phase_deadline_us_ = 0;
                }
            } else if (now > phase_deadline_us_) {
                fault(hid::fault::kDriveFault, "the drive did not enable within 10 s");
            }
            return;
        case ScanPhase::kHoming:
            if (table.homed && table.activity == drivers::TurntableActivity::kIdle) {
                log_info("homed", {{"position_deg", table.position_deg}});
                state_.begin(hid::DaemonState::kScanning, "homed", now);
                scan_phase_ = ScanPhase::kLightUp;
                phase_deadline_us_ = 0;
            } else if (now > phase_deadline_us_) {
                fault(hid::fault::kDriveFault, "homing did not complete within 120 s");
            }
            return;
        case ScanPhase::kLightUp: {
            if (phase_deadline_us_ == 0) {
                modbus::ChannelSettings wanted = host_light_[modbus::index_of(modbus::LightChannel::kPhoto)];
                wanted.enabled = true;
                if (wanted.intensity_permille == 0) wanted.intensity_permille = 800;
                wanted.strobe_mode = modbus::StrobeMode::kContinuous;
                const LimitedLight light = limit_settings(modbus::LightChannel::kPhoto, wanted,
                                                          config_.limits, std::nullopt, std::nullopt);
                auto ticket = light_->apply(modbus::LightChannel::kPhoto, light.settings);
                if (!ticket) {
                    finish_scan(false, "light request queue full");
                    return;
                }
                light_ticket_ = *ticket;
                light_ticket_done_ = false;
                phase_deadline_us_ = now + 3 * kSecond;
                return;
            }
            if (!light_ticket_done_) {
                if (now > phase_deadline_us_)
                    fault(hid::fault::kLightTimeout, "photo light: no answer within 3 s");
                return;
            }
            if (!light_ticket_error_.empty()) {
                fault(hid::fault::kLightFault, "photo light: " + light_ticket_error_);
                return;
            }
            lights_gpio(true);
            if (drivers::Status s = start_camera(scan_camera_config(config_), "scan"); !s) {
                fault(hid::fault::kCameraFault, s.message());
                return;
            }
            if (drivers::Status s = table_->spin(scan_speed_deg_per_s_); !s) {
                fault(hid::fault::kDriveFault, "spin: " + s.message());
                return;
            }
            at_speed_samples_ = 0;
            const double ramp_s = scan_speed_deg_per_s_ / config_.can.turntable.acceleration_deg_per_s2;
            phase_deadline_us_ = now + static_cast<MonotonicUs>((2.0 * ramp_s + 5.0) * 1e6);
            scan_phase_ = ScanPhase::kRampUp;
            return;
        }
        case ScanPhase::kRampUp:
            if (std::abs(table.velocity_deg_per_s - scan_speed_deg_per_s_) <= 0.02 * scan_speed_deg_per_s_) {
                ++at_speed_samples_;
            } else {
                at_speed_samples_ = 0;
            }
            if (at_speed_samples_ >= 5) {
                scan_->begin();
                capture_started_us_ = now;
                scan_phase_ = ScanPhase::kCapturing;
                const double turn_s = (360.0 + config_.calibration.scan_margin_deg) / scan_speed_deg_per_s_;
                phase_deadline_us_ = now + static_cast<MonotonicUs>((1.5 * turn_s + 5.0) * 1e6);
                log_info("scan_capture", {{"velocity_deg_per_s", table.velocity_deg_per_s}});
            } else if (now > phase_deadline_us_) {
                fault(hid::fault::kDriveFault, "turntable did not reach scan speed");
            }
            return;
        case ScanPhase::kCapturing:
            if (scan_->complete()) {
                capture_ended_us_ = now;
                (void)table_->stop();
                stop_camera();
                scan_phase_ = ScanPhase::kRampDown;
                phase_deadline_us_ = now + 30 * kSecond;
            } else if (now > phase_deadline_us_) {
                finish_scan(false, "scan did not complete in time (" +
                                       std::to_string(scan_->counters().frames_used) + " slits used)");
            }
            return;
        case ScanPhase::kRampDown:
            if (std::abs(table.velocity_deg_per_s) <= table_->config().standstill_deg_per_s ||
                now > phase_deadline_us_) {
                // The table stopped 360° + margin + the ramp past where it
                // started: turn it back to the nearest whole turn, so that the
                // subject faces the camera again (the next subject steps on
                // facing it; a tracking session sees the face, not a profile).
                // The capture is over: the light goes off first.
                lights_gpio(false);
                (void)light_->all_off();
                park_target_deg_ = std::round(table.position_deg / 360.0) * 360.0;
                if (std::abs(table.position_deg - park_target_deg_) > kParkToleranceDeg &&
                    table_->move_to(park_target_deg_)) {
                    scan_phase_ = ScanPhase::kParking;
                    phase_deadline_us_ = now + 30 * kSecond;
                    log_info("scan_park", {{"from_deg", table.position_deg}, {"to_deg", park_target_deg_}});
                } else {
                    finish_scan(true, "");
                }
            }
            return;
        case ScanPhase::kParking:
            if ((std::abs(table.position_deg - park_target_deg_) <= kParkToleranceDeg &&
                 std::abs(table.velocity_deg_per_s) <= table_->config().standstill_deg_per_s) ||
                now > phase_deadline_us_) {
                // The panorama is whole either way; a table that did not get
                // back in time is logged, not a reason to drop the session.
                if (now > phase_deadline_us_)
                    log_warning("scan_park_timeout", {{"at_deg", table.position_deg}});
                finish_scan(true, "");
            }
            return;
        case ScanPhase::kWriting: return;  // storage events end it
    }
}

void Daemon::scan_frame(const drivers::Frame& frame) {
    const drivers::AngleAt angle = table_->angle_at(frame.meta().mid_exposure_us);
    (void)scan_->on_frame(frame.view(), frame.meta(), angle);
}

void Daemon::finish_scan(bool complete, const std::string& reason) {
    const MonotonicUs now = monotonic_now_us();
    if (scan_phase_ == ScanPhase::kNone || scan_phase_ == ScanPhase::kWriting) return;
    const bool homing_only = scan_phase_ == ScanPhase::kHoming;
    if (!complete && table_->status().enabled) (void)table_->stop();
    stop_camera();
    lights_gpio(false);
    (void)light_->all_off();
    if (capture_ended_us_ < capture_started_us_) capture_ended_us_ = now;

    nlohmann::json meta = session_metadata(hid::SessionKind::kScan);
    meta["complete"] = complete;
    if (!complete) meta["incomplete_reason"] = reason;
    meta["scan"] = {{"columns", scan_args_.columns},
                    {"speed_deg_per_s", scan_speed_deg_per_s_},
                    {"options", scan_args_.options},
                    {"phase_at_end", to_string_phase(static_cast<int>(scan_phase_))}};
    meta["timings"] = {
        {"started_us", scan_started_us_},
        {"capture_started_us", capture_started_us_},
        {"capture_ended_us", capture_ended_us_},
        {"ended_us", now},
        {"capture_s", capture_started_us_ == 0 ? 0.0 : (capture_ended_us_ - capture_started_us_) / 1e6}};
    if (last_estop_reaction_us_ >= 0 && !complete) meta["estop_reaction_us"] = last_estop_reaction_us_;

    if (scan_ && !homing_only && scan_->counters().frames > 0) {
        const PanoramaResult pano = scan_->finish();
        meta["panorama"] = scan_->summary_json();
        PngBuffer image;
        image.width_px = pano.columns;
        image.height_px = pano.rows;
        image.stride_bytes = pano.columns * pano.channels;
        image.pixel = pano.channels == 3 ? drivers::PngPixel::kRgb8 : drivers::PngPixel::kGray8;
        image.pixels.assign(pano.pixels.begin(), pano.pixels.end());
        PngBuffer mask;
        mask.width_px = pano.columns;
        mask.height_px = pano.rows;
        mask.stride_bytes = pano.columns;
        mask.pixel = drivers::PngPixel::kGray8;
        mask.pixels.resize(static_cast<std::size_t>(pano.columns) * pano.rows);
        for (std::uint32_t y = 0; y < pano.rows; ++y) {
            std::copy(pano.column_mask.begin(), pano.column_mask.end(),
                      mask.pixels.begin() + static_cast<std::ptrdiff_t>(y) * pano.columns);
        }
        std::string angles = scan_->angles_csv();
        (void)storage_->write_png("panorama.png", std::move(image));
        (void)storage_->write_png("panorama_mask.png", std::move(mask));
        (void)storage_->write_file("angles.csv", std::vector<std::uint8_t>(angles.begin(), angles.end()));
    }
    // The storage thread writes `meta` as metadata.json, with every file's checksum.
    const bool posted = complete ? storage_->commit(meta) : storage_->abandon(reason, meta);
    if (!posted) log_error("storage", {{"error", "queue full at the end of the scan"}});
    log_notice("scan_end", {{"complete", complete},
                            {"reason", reason},
                            {"frames", scan_ ? scan_->counters().frames : 0ULL},
                            {"used", scan_ ? scan_->counters().frames_used : 0ULL}});
    scan_phase_ = ScanPhase::kWriting;
    scan_abort_reason_ = reason;
}

}  // namespace emask::firmware::daemon
