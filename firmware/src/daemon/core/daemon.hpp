// Daemon: emaskd's control loop (docs/firmware.md).
//
// One thread — this one — owns the GPIO lines, the CAN bus and turntable
// master, the camera, the tracker and the slit-scan assembler, and runs them
// from a single poll() loop that never waits for anything but its
// descriptors. Everything that can block is on its own thread behind a
// bounded queue: the HID link (HidService), the disk (StorageWorker) and the
// Modbus light controller (LightWorker). So an e-stop edge is acted on within
// one loop turn whatever the host, the disk or the light controller is doing.
//
// Activities (scan, tracking, homing) are small phase machines stepped by
// the loop; the DaemonStateMachine decides which commands are admitted and
// latches faults.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "daemon/core/safety_lines.hpp"
#include "daemon/core/turntable_worker.hpp"
#include "daemon/hid/hid_service.hpp"
#include "daemon/light/light_worker.hpp"
#include "daemon/pipeline/latency.hpp"
#include "daemon/pipeline/scan_pipeline.hpp"
#include "daemon/pipeline/tracking_pipeline.hpp"
#include "daemon/state/daemon_state.hpp"
#include "daemon/storage/storage_worker.hpp"
#include "emask/drivers/camera.hpp"
#include "emask/drivers/can_bus.hpp"
#include "emask/drivers/gpio.hpp"
#include "emask/drivers/turntable.hpp"
#include "emask/drivers/unique_fd.hpp"
#include "emask/firmware/board_config.hpp"
#include "emask/firmware/session_store.hpp"

namespace emask::firmware::daemon {

// Spots the tracker is sized for (InfoReply.max_spots, capped by what one
// frame's reports can carry at the link's report size).
inline constexpr std::size_t kMaxTrackedSpots = 256;

struct DaemonOptions {
    std::string firmware_version = "0.0.0";
    // How long the drive and the light controller may take to come up
    // before boot ends in Fault.
    std::chrono::milliseconds boot_timeout{15000};
    std::chrono::milliseconds status_period{50};
    // No frame for this long while the camera streams: kCameraStall.
    std::chrono::milliseconds camera_stall_timeout{1000};
    // Watchdog keep-alive (sd_notify WATCHDOG=1) period; 0 = not under a
    // systemd watchdog.
    std::chrono::microseconds watchdog_period{0};
};

class Daemon {
public:
    // Opens every device the board names and starts the worker threads.
    // Errors (one line naming the device, its URL and the config key):
    // whatever the drivers' open functions return. The light controller is
    // the exception: it is reached over a bus that may come later, so its
    // absence is a latched light_timeout fault, not a start-up error.
    static drivers::Expected<std::unique_ptr<Daemon>> create(BoardConfig config, DaemonOptions options);
    ~Daemon();
    Daemon(const Daemon&) = delete;
    Daemon& operator=(const Daemon&) = delete;

    // Runs until SIGTERM/SIGINT (handled through a signalfd). Returns the
    // process exit code.
    int run();

private:
    enum class ScanPhase : std::uint8_t {
        kNone,
        kEnabling,   // the drive is powered up again first (disabled after an e-stop's quick stop)
        kHoming,     // the drive homes first
        kLightUp,    // photo light written over Modbus, waiting for the answer
        kCameraUp,   // camera configured for the scan mode
        kRampUp,     // spinning up to scan speed
        kCapturing,  // slits into the assembler
        kRampDown,   // stop commanded, waiting for standstill
        kParking,    // back to the nearest whole turn: the subject faces the camera again
        kWriting,    // files handed to the storage thread
    };
    enum class TrackPhase : std::uint8_t { kNone, kLightUp, kRunning };
    double park_target_deg_ = 0;
    bool scan_home_ = false;  // kEnabling: home once enabled (else straight to the light)  // kParking: the
                              // whole turn the table returns to

    struct PendingLight {  // a set-light waiting for the controller's answer
        std::uint64_t ticket = 0;
        std::uint16_t request_id = 0;
        bool limited = false;
    };
    struct PendingClear {  // a clear-fault waiting for the drive to come back
        std::uint16_t request_id = 0;
        std::uint32_t mask = 0;
        drivers::MonotonicUs deadline_us = 0;
        drivers::MonotonicUs back_since_us = 0;  // the drive has looked healthy since then (0: not yet)
    };

    Daemon(BoardConfig config, DaemonOptions options);
    drivers::Status open_devices();
    void on_transition(const Transition& transition);

    // loop
    void loop_once(int timeout_ms);
    int next_timeout_ms(drivers::MonotonicUs now) const;
    void service_turntable();
    void service_safety_events();
    void service_camera(drivers::MonotonicUs now);
    void service_light_events();
    void service_storage_events();
    void service_commands();
    void service_boot(drivers::MonotonicUs now);
    void service_scan(drivers::MonotonicUs now);
    void service_tracking(drivers::MonotonicUs now);
    void service_health(drivers::MonotonicUs now);
    void publish_status(drivers::MonotonicUs now, bool send_now);
    void notify_watchdog(drivers::MonotonicUs now);

    // commands
    void handle(const protocol::hid::Command& command);
    void reply(std::uint16_t request_id, protocol::hid::Opcode opcode, protocol::hid::ResultCode code);
    void on_get_info(const protocol::hid::Command& command);
    void on_start_scan(std::uint16_t request_id, const protocol::hid::StartScan& args);
    void on_start_tracking(std::uint16_t request_id, const protocol::hid::StartTracking& args);
    void on_set_spots(std::uint16_t request_id, const protocol::hid::SetSpots& args);
    void on_stop(std::uint16_t request_id);
    void on_set_light(std::uint16_t request_id, const protocol::hid::SetLight& args);
    void on_clear_fault(std::uint16_t request_id, const protocol::hid::ClearFault& args);

    // activities
    void begin_scan(const protocol::hid::StartScan& args, const char* why);
    void scan_frame(const drivers::Frame& frame);
    void finish_scan(bool complete, const std::string& reason);
    void begin_tracking_lights();
    void tracking_frame(const drivers::Frame& frame, drivers::MonotonicUs dequeued_us);
    void finish_tracking(bool complete, const std::string& reason);
    drivers::Status start_camera(const drivers::CameraConfig& wanted, const char* mode);
    void stop_camera();

    // safety
    void on_estop(const SafetyEvent& event);
    void fault(std::uint32_t bits, const std::string& reason);
    void make_safe(const char* why);  // lights off (GPIO at once, Modbus after), motion stopped
    void abort_activity(const std::string& reason);
    void lights_gpio(bool on);

    nlohmann::json session_metadata(protocol::hid::SessionKind kind) const;
    nlohmann::json light_json() const;

    BoardConfig config_;
    DaemonOptions options_;
    DaemonStateMachine state_;

    std::unique_ptr<SafetyLines> lines_;      // the GPIO lines, with the e-stop watcher thread
    std::unique_ptr<TurntableWorker> table_;  // the CAN bus and the drive master, on their own thread
    std::unique_ptr<drivers::Camera>
        camera_;  // the tracking camera (also the photo camera unless the board has two)
    std::unique_ptr<drivers::Camera> photo_camera_;
    drivers::Camera* active_camera_ = nullptr;
    std::optional<SessionStore> store_;
    std::unique_ptr<HidService> hid_;
    std::unique_ptr<StorageWorker> storage_;
    std::unique_ptr<LightWorker> light_;
    LatencyRecorder latency_;
    std::unique_ptr<TrackingPipeline> tracking_;
    std::unique_ptr<ScanPipeline> scan_;

    drivers::UniqueFd signal_fd_;
    bool running_ = true;

    // boot
    drivers::MonotonicUs boot_started_us_ = 0;
    bool light_reported_ = false;

    // status
    drivers::MonotonicUs next_status_us_ = 0;
    drivers::MonotonicUs next_watchdog_us_ = 0;
    std::uint32_t frame_count_ = 0;
    std::uint32_t dropped_frames_ = 0;
    drivers::MonotonicUs last_frame_us_ = 0;
    std::uint32_t active_session_ = 0;
    bool session_open_ = false;

    // scan
    ScanPhase scan_phase_ = ScanPhase::kNone;
    protocol::hid::StartScan scan_args_{};
    double scan_speed_deg_per_s_ = 0;
    drivers::MonotonicUs phase_deadline_us_ = 0;
    drivers::MonotonicUs scan_started_us_ = 0;
    drivers::MonotonicUs capture_started_us_ = 0;
    drivers::MonotonicUs capture_ended_us_ = 0;
    int at_speed_samples_ = 0;
    std::uint64_t light_ticket_ = 0;
    bool light_ticket_done_ = false;
    std::string light_ticket_error_;
    std::string scan_abort_reason_;

    // tracking
    TrackPhase track_phase_ = TrackPhase::kNone;
    protocol::hid::StartTracking track_args_{};
    drivers::MonotonicUs track_started_us_ = 0;
    std::uint32_t strobe_width_us_ = 0;
    std::vector<tracker::Seed> seeds_;  // complete seed list from set-spots
    std::vector<tracker::Seed> seeds_building_;
    std::uint16_t seeds_expected_ = 0;
    bool seeds_ready_ = false;

    // light settings the host chose (set-light), applied within the limits
    std::array<protocol::modbus::ChannelSettings, protocol::modbus::kLightChannelCount> host_light_{};
    std::optional<PendingLight> pending_light_;
    std::optional<PendingClear> pending_clear_;
    LightHealth light_health_;
    bool lights_on_ = false;

    // log de-duplication and counters already acted on
    std::string last_can_error_;
    std::uint64_t seen_frames_refused_ = 0;
    std::uint64_t slow_turns_ = 0;  // loop turns longer than the e-stop budget

    // safety measurements (docs/firmware.md "Safety")
    std::int64_t last_estop_reaction_us_ = -1;
    bool estop_pressed_ = false;
};

}  // namespace emask::firmware::daemon
