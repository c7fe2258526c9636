// emaskd — the emask appliance daemon (docs/firmware.md).
//
//   emaskd --board FILE           run
//   emaskd --board FILE --check   validate the config, probe every device, exit
//
// Exit codes: 0 clean stop (or check passed), 1 a device failed (or check
// failed), 2 the board config is invalid (the daemon refuses to start).
#include <sched.h>
#include <systemd/sd-daemon.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "daemon/common/log.hpp"
#include "daemon/core/daemon.hpp"
#include "daemon/core/device_check.hpp"
#include "emask/firmware/board_config.hpp"

namespace {

constexpr int kExitDevice = 1;
constexpr int kExitConfig = 2;

// [daemon].realtime_priority: SCHED_FIFO for the whole process, before any
// thread starts, so that every thread (the frame path, the HID service, the
// workers) inherits it. Refused (no RLIMIT_RTPRIO, no CAP_SYS_NICE), the
// daemon runs on with the normal scheduler and says how to allow it.
void apply_realtime_priority(int priority) {
    namespace fw = emask::firmware;
    if (priority <= 0) return;
    sched_param p{};
    p.sched_priority = priority;
    if (::sched_setscheduler(0, SCHED_FIFO, &p) == 0) {
        fw::daemon::log_info("realtime_priority",
                             {{"policy", "SCHED_FIFO"}, {"priority", std::to_string(priority)}});
        return;
    }
    const int err = errno;
    fw::daemon::log_warning(
        "realtime_priority_refused",
        {{"priority", std::to_string(priority)},
         {"error", std::strerror(err)},
         {"hint",
          "daemon.realtime_priority needs LimitRTPRIO= in emaskd.service or CAP_SYS_NICE; "
          "running with the normal scheduler"}});
}

}  // namespace

int main(int argc, char** argv) {
    namespace fw = emask::firmware;
    CLI::App app{"emaskd: the emask capture appliance daemon (docs/firmware.md)"};
    std::string board;
    bool check = false;
    app.add_option("--board", board, "The board file, e.g. /etc/emask/board.toml or boards/sim/board.toml")
        ->required();
    app.add_flag("--check", check, "Validate the board file and probe every device, then exit");
    app.set_version_flag("--version", EMASK_VERSION);
    CLI11_PARSE(app, argc, argv);

    auto config = fw::load_board_config(board);
    if (!config) {
        // One line naming the file and the key; nothing is started.
        std::fprintf(stderr, "emaskd: %s\n", config.status().message().c_str());
        return kExitConfig;
    }
    if (check) {
        std::printf("%s", fw::describe(config.value()).c_str());
        return fw::daemon::check_devices(config.value(), stdout);
    }

    apply_realtime_priority(config.value().daemon.realtime_priority);

    fw::daemon::DaemonOptions options;
    options.firmware_version = EMASK_VERSION;
    std::uint64_t watchdog_usec = 0;
    if (sd_watchdog_enabled(0, &watchdog_usec) > 0)
        options.watchdog_period = std::chrono::microseconds(watchdog_usec);

    auto daemon = fw::daemon::Daemon::create(std::move(config.value()), options);
    if (!daemon) {
        fw::daemon::log_error("startup_failed", {{"error", daemon.status().message()}});
        return kExitDevice;
    }
    return daemon.value()->run();
}
