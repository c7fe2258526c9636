// The control loop: device set-up, the poll loop, Status, boot and health.
// Commands are in daemon_commands.cpp, the activities in daemon_scan.cpp and
// daemon_tracking.cpp, the safety reactions in daemon_safety.cpp.
#include "daemon/core/daemon.hpp"

#include <poll.h>
#include <signal.h>
#include <sys/signalfd.h>
#include <systemd/sd-daemon.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>

#include "daemon/common/log.hpp"

namespace emask::firmware::daemon {

namespace hid = protocol::hid;
using drivers::monotonic_now_us;
using drivers::MonotonicUs;

Daemon::Daemon(BoardConfig config, DaemonOptions options)
    : config_(std::move(config)),
      options_(std::move(options)),
      state_([this](const Transition& t) { on_transition(t); }) {}

Daemon::~Daemon() {
    // Safe state first: lights off and the table stopped, whatever happened.
    if (lines_) lights_gpio(false);
    if (table_ && table_->status().enabled) (void)table_->stop();
    if (active_camera_ != nullptr) (void)active_camera_->stop();
    // Workers: the storage thread ends an open session as incomplete before
    // the HID service (which it answers through) goes away.
    storage_.reset();
    light_.reset();
    hid_.reset();
    // The e-stop watcher holds a reference to the turntable worker: it goes
    // first (and cuts the light lines once more on its way out).
    lines_.reset();
}

drivers::Expected<std::unique_ptr<Daemon>> Daemon::create(BoardConfig config, DaemonOptions options) {
    std::unique_ptr<Daemon> daemon(new Daemon(std::move(config), std::move(options)));
    if (drivers::Status s = daemon->open_devices(); !s) return s;
    return daemon;
}

drivers::Status Daemon::open_devices() {
    // Signals first, so a SIGTERM during a slow device open is not lost.
    sigset_t mask;
    sigemptyset(&mask);
    sigaddset(&mask, SIGTERM);
    sigaddset(&mask, SIGINT);
    ::sigprocmask(SIG_BLOCK, &mask, nullptr);
    signal_fd_ = drivers::UniqueFd(::signalfd(-1, &mask, SFD_NONBLOCK | SFD_CLOEXEC));
    if (!signal_fd_) return drivers::Status::from_errno(errno, "signalfd");

    // GPIO carries the e-stop input: without it the appliance must not run.
    auto gpio = drivers::open_gpio(config_.gpio.chip, config_.gpio.lines, "gpio");
    if (!gpio) return gpio.status();

    auto store = SessionStore::open(config_.storage.path,
                                    StoreLimits{.max_bytes = config_.storage.max_bytes,
                                                .max_sessions = config_.storage.max_sessions,
                                                .min_free_bytes = config_.storage.min_free_bytes});
    if (!store) return {drivers::StatusCode::kIo, "storage.path: " + store.error().message()};
    store_.emplace(std::move(store.value()));
    for (const RecoveryAction& action : store_->recovery_report().recovery) {
        log_notice("store_recovery", {{"session", action.id}, {"detail", action.detail}});
    }

    auto endpoint = drivers::open_hid_device_endpoint(config_.usb.url, "usb.hid");
    if (!endpoint) return endpoint.status();
    HidServiceOptions hid_options;
    hid_options.status_period = options_.status_period;
    hid_options.frame_written = [this](const FrameTimes& t) { latency_.record(t); };
    hid_ = HidService::start(std::move(endpoint.value()), std::move(hid_options));
    storage_ = StorageWorker::start(*store_, *hid_);
    light_ = LightWorker::start(config_.modbus);

    auto bus = drivers::open_can_bus(config_.can.url, "can.bus");
    if (!bus) return bus.status();
    auto table = TurntableWorker::start(std::move(bus.value()), config_.can.turntable, "can");
    if (!table) return table.status();
    table_ = std::move(table.value());
    auto lines = SafetyLines::start(std::move(gpio.value()), *table_);
    if (!lines) return lines.status();
    lines_ = std::move(lines.value());

    auto camera = drivers::open_camera(config_.camera.tracking_camera.device, "camera.device");
    if (!camera) return camera.status();
    camera_ = std::move(camera.value());
    if (!config_.camera.photo_shares_tracking_camera) {
        auto photo = drivers::open_camera(config_.camera.photo_camera.device, "camera.photo.device");
        if (!photo) return photo.status();
        photo_camera_ = std::move(photo.value());
    }

    if (drivers::Status s = table_->enable(); !s) return s;
    boot_started_us_ = monotonic_now_us();
    log_info("boot", {{"board", config_.name},
                      {"firmware", options_.firmware_version},
                      {"hid", config_.usb.url},
                      {"can", config_.can.url},
                      {"camera", config_.camera.tracking_camera.url},
                      {"sessions", store_->session_count()}});
    return {};
}

void Daemon::on_transition(const Transition& t) {
    log_notice("state", {{"from", hid::to_string(t.from)}, {"to", hid::to_string(t.to)}, {"why", t.reason}});
    if (options_.watchdog_period.count() > 0 || std::getenv("NOTIFY_SOCKET") != nullptr) {
        const std::string status = std::string("STATUS=") + hid::to_string(t.to);
        sd_notify(0, status.c_str());
    }
    next_status_us_ = 0;  // report the change at once
}

int Daemon::run() {
    while (running_) {
        loop_once(next_timeout_ms(monotonic_now_us()));
    }
    log_notice("shutdown", {{"state", hid::to_string(state_.state())}});
    if (session_open_) abort_activity("daemon stopping");
    make_safe("daemon stopping");
    sd_notify(0, "STOPPING=1");
    return 0;
}

int Daemon::next_timeout_ms(MonotonicUs now) const {
    MonotonicUs next = std::min(next_status_us_, now + 100'000);
    if (next_watchdog_us_ != 0 && next_watchdog_us_ < next) next = next_watchdog_us_;
    if (next <= now) return 0;
    // Round up: waking a little late is fine, spinning on 0 ms is not.
    return static_cast<int>((next - now + 999) / 1000);
}

void Daemon::loop_once(int timeout_ms) {
    enum Slot { kSignal, kGpio, kCamera, kCommands, kLight, kStorage, kSlots };
    std::array<pollfd, kSlots> fds{};
    fds[kSignal] = {signal_fd_.get(), POLLIN, 0};
    fds[kGpio] = {lines_->event_fd(), POLLIN, 0};
    fds[kCamera] = {active_camera_ != nullptr ? active_camera_->wait_fd() : -1, POLLIN, 0};
    fds[kCommands] = {hid_->command_fd(), POLLIN, 0};
    fds[kLight] = {light_->event_fd(), POLLIN, 0};
    fds[kStorage] = {storage_->event_fd(), POLLIN, 0};
    const int n = ::poll(fds.data(), fds.size(), timeout_ms);
    if (n < 0 && errno != EINTR) {
        log_error("poll", {{"error", std::strerror(errno)}});
        return;
    }
    // Safety inputs before anything else.
    const MonotonicUs woke = monotonic_now_us();
    std::array<MonotonicUs, 6> stamps{};
    service_safety_events();
    stamps[0] = monotonic_now_us();
    const MonotonicUs now = monotonic_now_us();
    service_turntable();
    stamps[1] = monotonic_now_us();
    if (fds[kCamera].revents & POLLIN) service_camera(now);
    stamps[2] = monotonic_now_us();
    service_light_events();
    service_storage_events();
    stamps[3] = monotonic_now_us();
    service_commands();
    stamps[4] = monotonic_now_us();
    if (fds[kSignal].revents & POLLIN) {
        signalfd_siginfo info{};
        if (::read(signal_fd_.get(), &info, sizeof info) == static_cast<ssize_t>(sizeof info)) {
            log_notice("signal", {{"signal", ::strsignal(static_cast<int>(info.ssi_signo))}});
            running_ = false;
        }
    }
    const MonotonicUs after = monotonic_now_us();
    service_health(after);
    if (state_.state() == hid::DaemonState::kBoot) service_boot(after);
    service_scan(after);
    service_tracking(after);
    if (after >= next_status_us_) publish_status(after, false);
    notify_watchdog(after);
    stamps[5] = monotonic_now_us();
    // A turn longer than the e-stop budget delays every reaction: count it,
    // and log the first few with where the time went.
    if (stamps[5] - woke > static_cast<MonotonicUs>(config_.limits.estop_reaction_ms) * 1000U) {
        ++slow_turns_;
        if (slow_turns_ <= 20 || slow_turns_ % 100 == 0) {
            log_warning("loop_slow", {{"turn_us", stamps[5] - woke},
                                      {"gpio_us", stamps[0] - woke},
                                      {"camera_us", stamps[2] - stamps[1]},
                                      {"events_us", stamps[3] - stamps[2]},
                                      {"commands_us", stamps[4] - stamps[3]},
                                      {"rest_us", stamps[5] - stamps[4]},
                                      {"count", slow_turns_}});
        }
    }
}

void Daemon::service_turntable() {
    // The bus thread services the drive; here only its errors are logged
    // (the master has already judged them: a bus-off is a fault).
    if (std::string error = table_->take_bus_error(); !error.empty()) log_warning("can", {{"error", error}});
}

void Daemon::service_camera(MonotonicUs) {
    if (active_camera_ == nullptr) return;
    // Drain what is ready; each frame goes back to the driver at the end of
    // its iteration so the camera never runs out of buffers.
    for (int i = 0; i < 8; ++i) {
        auto frame = active_camera_->next_frame(std::chrono::milliseconds(0));
        if (!frame) {
            const drivers::StatusCode code = frame.status().code();
            if (code == drivers::StatusCode::kTimeout || code == drivers::StatusCode::kBusy) return;
            fault(hid::fault::kCameraFault, frame.status().message());
            return;
        }
        const MonotonicUs dequeued = monotonic_now_us();
        const drivers::FrameMeta& meta = frame->meta();
        ++frame_count_;
        dropped_frames_ += meta.dropped_before;
        last_frame_us_ = dequeued;
        state_.cause_gone(hid::fault::kCameraStall, dequeued);
        if (scan_phase_ == ScanPhase::kCapturing) {
            scan_frame(frame.value());
        } else if (track_phase_ == TrackPhase::kRunning) {
            tracking_frame(frame.value(), dequeued);
        }
    }
}

void Daemon::service_boot(MonotonicUs now) {
    const drivers::TurntableStatus table = table_->status();
    const bool drive_up = table.phase == drivers::TurntablePhase::kRunning && table.enabled;
    if (drive_up && light_reported_) {
        state_.finish_boot(now);
        sd_notify(0, "READY=1");
        return;
    }
    if (now - boot_started_us_ > static_cast<MonotonicUs>(options_.boot_timeout.count()) * 1000U) {
        if (!drive_up) {
            fault(hid::fault::kDriveFault,
                  std::string("drive did not come up at boot: ") +
                      (table.faulted() ? table.fault_text() : drivers::to_string(table.phase)));
        }
        if (!light_reported_) fault(hid::fault::kLightTimeout, "light controller did not answer at boot");
        state_.finish_boot(now);
        sd_notify(0, "READY=1");
    }
}

void Daemon::service_health(MonotonicUs now) {
    // Drive: the master keeps the first fault with a message.
    const drivers::TurntableStatus table = table_->status();
    constexpr std::uint32_t kDriveBits = hid::fault::kDriveFault | hid::fault::kDriveHeartbeat;
    if (table.faulted()) {
        const std::uint32_t bit = (table.fault == drivers::TurntableFault::kHeartbeatLost ||
                                   table.fault == drivers::TurntableFault::kPdoTimeout ||
                                   table.fault == drivers::TurntableFault::kNodeReset)
                                      ? hid::fault::kDriveHeartbeat
                                      : hid::fault::kDriveFault;
        if ((state_.active_causes() & bit) == 0) fault(bit, std::string("drive: ") + table.fault_text());
    } else if ((state_.active_causes() & kDriveBits) != 0 &&
               table.phase == drivers::TurntablePhase::kRunning) {
        state_.cause_gone(kDriveBits, now);
    }

    // Camera stall: streaming but silent.
    if (active_camera_ != nullptr && active_camera_->state() == drivers::CameraState::kStreaming &&
        last_frame_us_ != 0 &&
        now - last_frame_us_ > static_cast<MonotonicUs>(options_.camera_stall_timeout.count()) * 1000U &&
        (state_.active_causes() & hid::fault::kCameraStall) == 0) {
        fault(hid::fault::kCameraStall, "camera: no frame for " +
                                            std::to_string((now - last_frame_us_) / 1000U) + " ms (" +
                                            active_camera_->url() + ")");
    }

    // HID: frames the host could not take are a warning (they are on disk).
    const HidServiceStats hs = hid_->stats();
    if (hs.frames_refused > seen_frames_refused_) {
        seen_frames_refused_ = hs.frames_refused;
        if ((state_.latched_faults() & hid::fault::kHidOverflow) == 0) {
            state_.raise(hid::fault::kHidOverflow, "HID frame queue full: the host is not reading", now);
        }
    } else if ((state_.active_causes() & hid::fault::kHidOverflow) != 0 &&
               hs.link == drivers::HidLinkState::kUp) {
        state_.cause_gone(hid::fault::kHidOverflow, now);
    }

    // A clear-fault waiting for the drive to come back.
    if (pending_clear_) {
        // Back means healthy for longer than the heartbeat timeout: a drive
        // that is brought up again but still sends no heartbeat faults
        // within that time, and its cause is then not gone.
        const bool healthy =
            !table.faulted() && table.phase == drivers::TurntablePhase::kRunning && table.enabled;
        if (!healthy) {
            pending_clear_->back_since_us = 0;
        } else if (pending_clear_->back_since_us == 0) {
            pending_clear_->back_since_us = now;
        }
        const MonotonicUs settle_us =
            (static_cast<MonotonicUs>(table_->config().heartbeat_timeout_ms) + 200U) * 1000U;
        const bool drive_back = healthy && now - pending_clear_->back_since_us >= settle_us;
        if (drive_back || now >= pending_clear_->deadline_us) {
            if (drive_back) state_.cause_gone(kDriveBits, now);
            const auto result = state_.clear(pending_clear_->mask, now);
            log_notice("clear_fault", {{"cleared", result.cleared}, {"still_active", result.still_active}});
            reply(pending_clear_->request_id, hid::Opcode::kClearFault, result.code);
            pending_clear_.reset();
        }
    }
}

void Daemon::publish_status(MonotonicUs now, bool send_now) {
    hid::Status s;
    s.state = state_.state();
    if (s.state == hid::DaemonState::kScanning && scan_) {
        s.progress_permille = static_cast<std::uint16_t>(std::clamp(scan_->progress(), 0.0, 1.0) * 1000.0);
    }
    s.fault_bits = state_.latched_faults();
    s.timestamp_us = now;
    s.session_id = session_open_ ? active_session_ : 0;
    s.frame_count = frame_count_;
    s.dropped_frame_count = dropped_frames_;
    s.undelivered_report_count =
        static_cast<std::uint32_t>(std::min<std::uint64_t>(hid_->stats().undelivered(), UINT32_MAX));
    hid_->publish_status(s, send_now);
    next_status_us_ = now + static_cast<MonotonicUs>(options_.status_period.count()) * 1000U;
}

void Daemon::notify_watchdog(MonotonicUs now) {
    if (options_.watchdog_period.count() <= 0) return;
    if (now < next_watchdog_us_) return;
    // Only a loop that is turning feeds the watchdog: a hung control thread
    // gets the daemon restarted (and the light controller's own watchdog
    // switches the lights off meanwhile).
    sd_notify(0, "WATCHDOG=1");
    next_watchdog_us_ = now + static_cast<MonotonicUs>(options_.watchdog_period.count()) / 2U;
}

}  // namespace emask::firmware::daemon
