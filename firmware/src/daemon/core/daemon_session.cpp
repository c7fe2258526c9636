// Session bookkeeping on the control thread: what goes into metadata.json,
// and the storage thread's answers (session begun, committed, failed).
#include "daemon/common/log.hpp"
#include "daemon/core/daemon.hpp"
#include "emask/firmware/config/board_config_json.hpp"

namespace emask::firmware::daemon {

namespace hid = protocol::hid;
namespace modbus = protocol::modbus;
using drivers::monotonic_now_us;

nlohmann::json Daemon::light_json() const {
    nlohmann::json channels = nlohmann::json::object();
    for (modbus::LightChannel c : modbus::kAllLightChannels) {
        const modbus::ChannelSettings& s = light_health_.settings.channel(c);
        channels[modbus::to_string(c)] = {{"enabled", s.enabled},
                                          {"intensity_permille", s.intensity_permille},
                                          {"strobe_mode", modbus::to_string(s.strobe_mode)},
                                          {"strobe_width_us", s.strobe_width_us},
                                          {"max_duty_permille", s.max_duty_permille}};
    }
    return {{"channels", channels},
            {"max_temperature_c", light_health_.max_temperature_c},
            {"healthy", light_health_.healthy()}};
}

nlohmann::json Daemon::session_metadata(hid::SessionKind kind) const {
    const nlohmann::json board = board_config_to_json(config_);
    nlohmann::json camera;
    const drivers::Camera* cam = active_camera_;
    if (cam != nullptr) {
        const drivers::CameraConfig& c = cam->active_config();
        camera = {
            {"url", cam->url()},
            {"width_px", cam->stream_format().width_px},
            {"height_px", cam->stream_format().height_px},
            {"format", drivers::to_string(cam->stream_format().format)},
            {"frame_duration_us", c.frame_duration_us},
            {"exposure_us", c.exposure_us ? nlohmann::json(*c.exposure_us) : nlohmann::json(nullptr)},
            {"analogue_gain", c.analogue_gain ? nlohmann::json(*c.analogue_gain) : nlohmann::json(nullptr)}};
    } else {
        camera = board.value("camera", nlohmann::json::object());
    }
    return {{"kind", kind == hid::SessionKind::kScan ? "scan" : "track"},
            {"firmware_version", options_.firmware_version},
            {"board", {{"name", config_.name}, {"file", config_.file}, {"description", config_.description}}},
            {"camera", camera},
            {"calibration", board.value("calibration", nlohmann::json::object())},
            {"limits", board.value("limits", nlohmann::json::object())},
            {"light", light_json()},
            {"clock", "CLOCK_MONOTONIC microseconds (camera, turntable and HID timestamps)"}};
}

void Daemon::service_storage_events() {
    StorageEvent event;
    while (storage_->pop_event(event)) {
        switch (event.kind) {
            case StorageEvent::Kind::kSessionBegun:
                active_session_ = event.session_id;
                session_open_ = true;
                log_info("session_begin", {{"session", event.session_id}});
                break;
            case StorageEvent::Kind::kSessionBeginFailed:
                if (event.code == hid::ResultCode::kBusy) {
                    // A begin while another session was open: that one goes on.
                    log_error("session_begin_refused", {{"why", event.message}});
                    break;
                }
                session_open_ = false;
                fault(hid::fault::kStorageFault, "cannot begin a session: " + event.message);
                break;
            case StorageEvent::Kind::kWriteFailed:
                fault(hid::fault::kStorageFault,
                      "session " + std::to_string(event.session_id) + ": " + event.message);
                break;
            case StorageEvent::Kind::kSessionCommitted:
            case StorageEvent::Kind::kSessionAbandoned: {
                const bool committed = event.kind == StorageEvent::Kind::kSessionCommitted;
                log_notice(
                    "session_end",
                    {{"session", event.session_id}, {"complete", committed}, {"detail", event.message}});
                // The end of an earlier session can arrive after the next one
                // began (stop tracking, start a scan at once): it only closes
                // its own.
                if (event.session_id != active_session_) break;
                session_open_ = false;
                if (scan_phase_ == ScanPhase::kWriting) {
                    scan_phase_ = ScanPhase::kNone;
                    scan_.reset();
                    if (state_.state() == hid::DaemonState::kScanning ||
                        state_.state() == hid::DaemonState::kHoming) {
                        state_.end_activity(committed ? "scan complete" : scan_abort_reason_,
                                            monotonic_now_us());
                    }
                }
                break;
            }
        }
    }
}

}  // namespace emask::firmware::daemon
