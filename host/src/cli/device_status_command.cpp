// `emask status [--watch] [--json]`: what the appliance is doing (get-info +
// get-status); with --watch a line per Status change, at least once a
// second, until Ctrl-C (exit 0) or the link stays lost for over 5 s (exit 1).
#include <chrono>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <memory>
#include <optional>

#include "cli/device_commands.hpp"
#include "cli/device_interrupt.hpp"
#include "cli/device_json.hpp"
#include "cli/device_options.hpp"

namespace emask::host::cli {

namespace {

namespace ph = protocol::hid;
using drivers::MonotonicUs;

constexpr MonotonicUs kLinkLostAfterUs =
    1'000'000;  // Status comes at 10–30 Hz: a second of silence is a loss
constexpr MonotonicUs kGiveUpAfterUs = 5'000'000;  // the specification's "lost for > 5 s"
constexpr MonotonicUs kHeartbeatUs = 1'000'000;    // a line at least once a second

struct StatusOptions {
    DeviceOptions device;
    bool watch = false;
    bool json = false;
};

// Host wall clock for --watch lines: "06:30:12.345".
std::string clock_now() {
    const auto now = std::chrono::system_clock::now();
    const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count();
    const auto seconds = static_cast<std::time_t>(ms / 1000);
    std::tm utc{};
    gmtime_r(&seconds, &utc);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%02d:%02d:%02d.%03d", utc.tm_hour, utc.tm_min, utc.tm_sec,
                  static_cast<int>(ms % 1000));
    return buf;
}

// What a user watches for; the frame counter and the timestamp change in
// every report and would make every report a "change".
bool differs(const ph::Status& a, const ph::Status& b) {
    return a.state != b.state || a.progress_permille != b.progress_permille || a.fault_bits != b.fault_bits ||
           a.session_id != b.session_id || a.dropped_frame_count != b.dropped_frame_count ||
           a.undelivered_report_count != b.undelivered_report_count;
}

void print_once(const std::string& url, const ph::Status& s, const ph::InfoReply& info, bool json) {
    if (json) {
        std::cout << status_json(s, info).dump(2) << "\n";
        return;
    }
    const std::vector<std::string> faults = fault_list(s.fault_bits);
    std::string fault_text;
    for (const std::string& f : faults) fault_text += (fault_text.empty() ? "" : ",") + f;
    std::printf("device       %s\n", url.c_str());
    std::printf("state        %s\n", ph::to_string(s.state));
    std::printf("progress     %u ‰\n", static_cast<unsigned>(s.progress_permille));
    std::printf("faults       %s (0x%03x)\n", fault_text.empty() ? "none" : fault_text.c_str(),
                static_cast<unsigned>(s.fault_bits));
    std::printf("session      %u\n", static_cast<unsigned>(s.session_id));
    std::printf("frames       %u (dropped %u)\n", static_cast<unsigned>(s.frame_count),
                static_cast<unsigned>(s.dropped_frame_count));
    std::printf("undelivered  %u reports\n", static_cast<unsigned>(s.undelivered_report_count));
    std::printf("firmware     %s\n", std::string(info.firmware_version.view()).c_str());
    std::printf("board        %s\n", std::string(info.board_name.view()).c_str());
    std::printf("report size  %zu bytes\n", ph::report_bytes(info.report_size));
    std::printf("protocol     %u\n", static_cast<unsigned>(info.protocol_version));
    std::fflush(stdout);
}

void print_watch_line(const ph::Status& s, const ph::InfoReply& info, bool json) {
    if (json)
        std::cout << status_json(s, info).dump() << "\n";
    else
        std::cout << clock_now() << " " << status_line(s) << "\n";
    std::cout.flush();
}

int watch(device::DeviceClient& client, const ph::InfoReply& info, const ph::Status& first, bool json) {
    client.keep_status_history(false);  // a watch may run for days
    std::optional<ph::Status> latest;
    MonotonicUs latest_us = drivers::monotonic_now_us();
    client.on_status([&](const device::ReceivedStatus& r) {
        latest = r.status;
        latest_us = r.received_us;
    });
    ph::Status printed = first;
    MonotonicUs printed_us = drivers::monotonic_now_us();
    print_watch_line(first, info, json);
    bool lost = false;
    while (!InterruptGuard::interrupted()) {
        client.pump(std::chrono::milliseconds(100));
        const MonotonicUs now = drivers::monotonic_now_us();
        const MonotonicUs silent_us = now > latest_us ? now - latest_us : 0;
        if (silent_us > kLinkLostAfterUs) {
            if (!lost) {
                std::cerr << "emask status: link lost (no Status for " << silent_us / 1000 << " ms)\n";
                lost = true;
            }
            if (silent_us > kGiveUpAfterUs)
                throw CommandFailure(kExitDevice, "link lost for more than 5 s (" + client.url() + ")");
            continue;
        }
        if (!latest) continue;
        if (lost) {
            std::cerr << "emask status: link back\n";
            lost = false;
            printed_us = 0;  // show where it is now at once
        }
        if (differs(*latest, printed) || now - printed_us >= kHeartbeatUs) {
            print_watch_line(*latest, info, json);
            printed = *latest;
            printed_us = now;
        }
    }
    return kExitOk;  // Ctrl-C: the documented way to end a watch
}

int run_status(const CLI::App& cmd, const StatusOptions& o) {
    reject_extras(cmd);
    std::optional<InterruptGuard> guard;  // only a watch ends on Ctrl-C; a one-off status just ends
    if (o.watch) guard.emplace();
    device::DeviceClient client = connect_device(o.device);
    auto info = client.info();
    if (!info) throw CommandFailure(exit_code_for(info.status()), "get-info: " + info.status().message());
    auto status = client.status();
    if (!status)
        throw CommandFailure(exit_code_for(status.status()), "get-status: " + status.status().message());
    if (!o.watch) {
        print_once(client.url(), *status, *info, o.json);
        return kExitOk;
    }
    return watch(client, *info, *status, o.json);
}

}  // namespace

void add_status_command(CLI::App& app) {
    auto opts = std::make_shared<StatusOptions>();
    CLI::App* cmd = app.add_subcommand("status", "Show the appliance's state, faults and counters");
    cmd->allow_extras();
    add_device_options(*cmd, opts->device);
    cmd->add_flag("--watch", opts->watch, "Keep printing: a line per change, at least 1 Hz, until Ctrl-C");
    cmd->add_flag("--json", opts->json, "JSON (one object per line with --watch)");
    cmd->callback([cmd, opts] { run_as_callback("status", [&] { return run_status(*cmd, *opts); }); });
}

}  // namespace emask::host::cli
