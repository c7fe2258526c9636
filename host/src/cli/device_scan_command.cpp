// `emask scan --out DIR`: scan the subject on the turntable (start-scan),
// show the progress, wait until the daemon leaves homing/scanning, then pull
// the session into DIR. Ctrl-C or --timeout-s sends stop and pulls the
// partial session, so no recorded data is lost.
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <system_error>

#include "cli/device_commands.hpp"
#include "cli/device_interrupt.hpp"
#include "cli/device_json.hpp"
#include "cli/device_options.hpp"
#include "cli/device_progress.hpp"
#include "cli/device_session_wait.hpp"

namespace emask::host::cli {

namespace {

namespace ph = protocol::hid;
using drivers::MonotonicUs;

constexpr MonotonicUs kLinkGiveUpUs = 10'000'000;  // a replug or a daemon restart takes a few seconds
constexpr MonotonicUs kStopWaitUs = 15'000'000;    // stop → the table decelerates and the session ends

struct ScanOptions {
    DeviceOptions device;
    std::string out;
    std::string columns = "2048";
    std::string speed_deg_per_s = "36";
    std::string timeout_s = "180";
    bool no_home = false;
    bool json = false;
};

bool scanning(const ph::Status& s) {
    return s.state == ph::DaemonState::kHoming || s.state == ph::DaemonState::kScanning;
}

// The progress display: one bar for homing, then one for the scan itself.
class ScanProgress {
public:
    explicit ScanProgress(std::uint16_t columns) : columns_(columns) {}
    void show(const ph::Status& s) {
        if (s.state != state_ || !bar_) {
            if (bar_) bar_->update(1000, 1000);
            state_ = s.state;
            const bool homing = s.state == ph::DaemonState::kHoming;
            bar_ = std::make_unique<ProgressBar>(std::cerr, homing ? "homing" : "scan", ProgressUnit::kCount,
                                                 ProgressBar::stderr_is_tty(), homing ? "‰" : "columns");
        }
        if (s.state == ph::DaemonState::kHoming)
            bar_->update(s.progress_permille, 1000);
        else
            bar_->update(static_cast<std::uint64_t>(s.progress_permille) * columns_ / 1000, columns_);
    }
    void finish() {
        if (bar_) bar_->finish();
    }

private:
    std::uint16_t columns_;
    ph::DaemonState state_ = ph::DaemonState::kBoot;
    std::unique_ptr<ProgressBar> bar_;
};

std::string describe(const ph::Status& s) {
    std::string text = ph::to_string(s.state);
    if (s.fault_bits != 0) text += " (faults: " + device::fault_names(s.fault_bits) + ")";
    return text;
}

void send_stop(device::DeviceClient& client, const std::string& why) {
    std::cerr << "emask scan: " << why << ": sending stop\n";
    auto reply = client.command(ph::Stop{});
    if (!reply)
        std::cerr << "emask scan: stop: " << reply.status().message() << "\n";
    else if (const drivers::Status checked = device::check_reply(*reply, client.last_status()); !checked)
        std::cerr << "emask scan: stop: " << checked.message() << "\n";
}

int run_scan(const CLI::App& cmd, const ScanOptions& o) {
    reject_extras(cmd);
    if (o.out.empty())
        throw CommandFailure(kExitUsage, "--out DIR is required (where the session's files go)");
    const auto columns = static_cast<std::uint16_t>(parse_unsigned("--columns", o.columns, 1, 65535));
    const double speed = parse_positive("--speed", o.speed_deg_per_s, 3600.0);
    const auto speed_mdeg_per_s = static_cast<std::uint32_t>(std::lround(speed * 1000.0));
    if (speed_mdeg_per_s < 1) throw CommandFailure(kExitUsage, "--speed: at least 0.001 deg/s");
    const double timeout_s = parse_positive("--timeout-s", o.timeout_s, 86400.0);
    std::error_code ec;
    std::filesystem::create_directories(o.out, ec);
    if (ec || !std::filesystem::is_directory(o.out))
        throw CommandFailure(kExitUsage, "--out: cannot create the directory '" + o.out + "'" +
                                             (ec ? ": " + ec.message() : std::string()));

    const InterruptGuard guard;
    device::DeviceClient client = connect_device(o.device);
    if (InterruptGuard::interrupted())
        throw CommandFailure(kExitDevice, "interrupted before the scan started");
    const std::uint16_t options = o.no_home ? 0 : ph::scan_option::kHomeFirst;
    const ph::Reply started = command_or_throw(client, ph::StartScan{columns, speed_mdeg_per_s, options});
    if (started.result == ph::ResultCode::kLimited)
        std::cerr << "emask scan: the appliance clamped a value to its board limit (limited)\n";
    auto begun = client.wait_status([](const ph::Status& s) { return scanning(s) && s.session_id != 0; },
                                    std::chrono::seconds(5));
    if (!begun) {
        // It may have ended already (a fault at once): its session still counts.
        const auto& last = client.last_status();
        if (!last || last->session_id == 0)
            throw CommandFailure(kExitDevice, "the scan did not start: " + begun.status().message());
        begun = *last;
    }
    const std::uint32_t session_id = begun->session_id;
    std::cerr << "emask scan: session " << session_id << ": " << columns << " columns at " << speed
              << " deg/s" << (o.no_home ? "" : ", homing first") << "\n";

    ScanProgress progress(columns);
    const MonotonicUs t0 = drivers::monotonic_now_us();
    const auto deadline_us = t0 + static_cast<MonotonicUs>(timeout_s * 1e6);
    MonotonicUs stop_sent_us = 0;
    std::string stopped_because;
    bool timed_out = false;
    ph::Status last = *begun;
    MonotonicUs last_status_us = t0;
    client.on_status([&](const device::ReceivedStatus& r) {
        last = r.status;
        last_status_us = r.received_us;
    });
    while (scanning(last)) {
        progress.show(last);
        client.pump(std::chrono::milliseconds(100));
        const MonotonicUs now = drivers::monotonic_now_us();
        // Host times from different moments: never let an unsigned difference wrap.
        const auto since = [now](MonotonicUs then) { return now > then ? now - then : MonotonicUs{0}; };
        if (since(last_status_us) > kLinkGiveUpUs) {
            progress.finish();
            throw CommandFailure(kExitDevice, "link lost during the scan (no Status for 10 s); session " +
                                                  std::to_string(session_id) +
                                                  " stays on the appliance: pull it with `emask sessions "
                                                  "pull " +
                                                  std::to_string(session_id) + " --out DIR`");
        }
        if (stop_sent_us == 0 && (InterruptGuard::interrupted() || now > deadline_us)) {
            progress.finish();
            timed_out = !InterruptGuard::interrupted();
            stopped_because = timed_out ? "timed out after " + o.timeout_s + " s" : "interrupted (Ctrl-C)";
            InterruptGuard::let_next_one_kill();
            send_stop(client, stopped_because);
            stop_sent_us = drivers::monotonic_now_us();
        }
        if (stop_sent_us != 0 && since(stop_sent_us) > kStopWaitUs)
            throw CommandFailure(kExitDevice,
                                 "the appliance is still " + describe(last) + " 15 s after stop");
    }
    progress.finish();
    client.on_status({});
    std::cerr << "emask scan: the appliance is " << describe(last) << "\n";
    InterruptGuard::let_next_one_kill();  // from here a Ctrl-C leaves .partial files a pull resumes

    auto listed = wait_until_listed(client, session_id, std::chrono::seconds(15));
    if (!listed) throw CommandFailure(kExitDevice, listed.status().message());
    const device::PullResult result = pull_with_progress(client, session_id, o.out);
    std::uint64_t bytes = 0;
    for (const device::PulledFile& f : result.files) bytes += f.bytes;
    if (o.json)
        std::cout << pull_result_json(result).dump(2) << "\n";
    else
        std::cout << "session " << session_id << " " << (result.complete ? "complete" : "incomplete") << ": "
                  << result.files.size() << " files, " << bytes << " bytes in " << o.out << "\n";
    if (timed_out)
        throw CommandFailure(kExitDevice, stopped_because + "; the partial session is in " + o.out);
    if (!result.complete) {
        const std::string reason = !result.incomplete_reason.empty() ? result.incomplete_reason
                                   : !stopped_because.empty()        ? stopped_because
                                                                     : "ended " + describe(last);
        throw CommandFailure(kExitIncomplete, "session " + std::to_string(session_id) + " is incomplete (" +
                                                  reason + "); its files are kept in " + o.out);
    }
    return kExitOk;
}

}  // namespace

void add_scan_command(CLI::App& app) {
    auto opts = std::make_shared<ScanOptions>();
    CLI::App* cmd = app.add_subcommand("scan", "Scan the subject on the turntable and pull the session");
    cmd->allow_extras();
    add_device_options(*cmd, opts->device);
    cmd->add_option("--out", opts->out, "Directory for the session's files (created)");
    cmd->add_option("--columns", opts->columns, "Panorama columns (default 2048)");
    cmd->add_option("--speed", opts->speed_deg_per_s, "Turntable speed, deg/s (default 36)");
    cmd->add_flag("--no-home", opts->no_home, "Do not home the turntable first");
    cmd->add_option("--timeout-s", opts->timeout_s, "Give up (stop, pull what there is, exit 1) after S s");
    cmd->add_flag("--json", opts->json, "Print the pulled session as JSON");
    cmd->callback([cmd, opts] { run_as_callback("scan", [&] { return run_scan(*cmd, *opts); }); });
}

}  // namespace emask::host::cli
