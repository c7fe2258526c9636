// Scan scenarios (docs/testing-e2e.md): `emask scan` running when the e-stop
// is pressed or the drive's heartbeat stops. The CLI must exit 4 naming the
// fault and keep the partial session (every file CRC-checked against the
// metadata and byte-identical to the device's blobs); the appliance reacts as
// docs/firmware.md says (table stopped, lights dark, fault latched) and is
// usable again once the cause is gone and `emask clear-fault` clears it.
#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "pulled_session.hpp"
#include "scenario.hpp"
#include "sim_status.hpp"

namespace emask::e2e {
namespace {

using namespace std::chrono_literals;
using firmware::daemon::testing::sim_status;

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Waits until the simulated table turns at least `deg_per_s` (the scan is
// capturing: `--no-home` starts the turn at once).
drivers::Status wait_table_turning(const Scenario& s, double deg_per_s, std::chrono::milliseconds timeout) {
    const auto t0 = std::chrono::steady_clock::now();
    while (seconds_since(t0) * 1000.0 < static_cast<double>(timeout.count())) {
        auto st = sim_status(s.app->sim);
        if (!st) return st.status();
        if (std::abs(st->velocity_deg_per_s) >= deg_per_s) return drivers::Status::ok();
        std::this_thread::sleep_for(50ms);
    }
    return drivers::Status(drivers::StatusCode::kTimeout, "the table never reached the scan speed");
}

bool has_fault(const nlohmann::json& status, const std::string& name) {
    const auto f = status.find("faults");
    if (f == status.end() || !f->is_array()) return false;
    for (const auto& n : *f)
        if (n.is_string() && n.get<std::string>() == name) return true;
    return false;
}

// The newest session of `emask sessions list --json`.
drivers::Expected<nlohmann::json> newest_session(const Scenario& s) {
    const CliResult r = s.cli({"sessions", "list", "--json"}, 20s);
    if (r.exit_code != 0) return drivers::Status(drivers::StatusCode::kIo, r.describe(400));
    auto j = nlohmann::json::parse(r.out, nullptr, false);
    if (j.is_discarded() || !j.is_array() || j.empty())
        return drivers::Status(drivers::StatusCode::kProtocol, "sessions list --json: " + r.out);
    return j.front();
}

// The partial scan in `dir` is whole: every file the daemon wrote, checked
// against metadata.json and against the device's own blobs.
void expect_partial_scan_kept(const Scenario& s, const std::string& dir, const std::string& reason_word) {
    auto pulled = check_pulled_session(dir);
    ASSERT_TRUE(pulled) << pulled.status().message();
    EXPECT_TRUE(pulled->problems.empty()) << pulled->describe();
    for (const char* name : {"panorama.png", "panorama_mask.png", "angles.csv", "metadata.json"})
        EXPECT_TRUE(pulled->has(name)) << name << " was not pulled into " << dir;
    EXPECT_TRUE(pulled->has_metadata);
    EXPECT_FALSE(pulled->complete());
    EXPECT_TRUE(mentions(pulled->incomplete_reason(), reason_word)) << pulled->incomplete_reason();
    EXPECT_GE(pulled->listed.size(), 3U);  // panorama, mask, angles at least

    auto newest = newest_session(s);
    ASSERT_TRUE(newest) << newest.status().message();
    EXPECT_EQ(newest->value("kind", ""), "scan");
    EXPECT_EQ(newest->value("complete", true), false);
    const auto id = newest->value("session_id", 0U);
    ASSERT_NE(id, 0U);
    auto c = s.host_client();
    ASSERT_TRUE(c) << c.status().message();
    const auto differ = compare_with_device(*c, id, dir, pulled->files);
    EXPECT_TRUE(differ.empty()) << differ.front();
}

// A short complete scan through the CLI: the appliance is usable again.
void expect_scan_completes(const Scenario& s, const std::string& dir) {
    const CliResult r = s.cli(
        {"scan", "--out", dir, "--columns", "512", "--speed", "60", "--timeout-s", "60", "--json"}, 90s);
    ASSERT_EQ(r.exit_code, 0) << r.describe() << "\n" << s.diagnostics();
    auto pulled = check_pulled_session(dir);
    ASSERT_TRUE(pulled) << pulled.status().message();
    EXPECT_TRUE(pulled->problems.empty()) << pulled->describe();
    EXPECT_TRUE(pulled->complete());
    EXPECT_TRUE(pulled->has("panorama.png"));
    auto result = nlohmann::json::parse(r.out, nullptr, false);
    ASSERT_FALSE(result.is_discarded()) << "scan --json printed: " << r.out;
    EXPECT_EQ(result.value("complete", false), true) << r.out;
}

TEST(E2eScan, EstopMidScanExitsIncompleteKeepsThePartialSessionAndScansAgainAfterClearFault) {
    auto s = Scenario::start();
    ASSERT_TRUE(s) << s.status().message();
    const Scenario& sc = **s;
    TempDir tmp;
    const std::string out = tmp / "scan";
    auto scan = sc.spawn(
        {"scan", "--out", out, "--columns", "2048", "--speed", "60", "--no-home", "--timeout-s", "60"});
    ASSERT_TRUE(scan) << scan.status().message();
    ASSERT_TRUE(wait_table_turning(sc, 50.0, 20s)) << scan->err_so_far() << "\n" << sc.diagnostics();
    std::this_thread::sleep_for(1000ms);  // a sixth of the turn captured
    ASSERT_TRUE(scan->running()) << scan->wait(1s).describe();

    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_TRUE(sc.app->ctl("fault gpio.estop on"));
    // The documented reaction (docs/firmware.md): quick stop, every light
    // off; polled on the simulator while the CLI pulls the partial session.
    double stopped_s = -1, dark_s = -1;
    while (seconds_since(t0) < 4.0 && (stopped_s < 0 || dark_s < 0)) {
        auto st = sim_status(sc.app->sim);
        ASSERT_TRUE(st) << st.status().message();
        if (stopped_s < 0 && std::abs(st->velocity_deg_per_s) < 1.0) stopped_s = seconds_since(t0);
        if (dark_s < 0 && !st->any_light_output_on()) dark_s = seconds_since(t0);
        std::this_thread::sleep_for(20ms);
    }
    report_figure("estop_table_below_1dps_s", stopped_s, "s");
    report_figure("estop_lights_dark_s", dark_s, "s");
    EXPECT_GE(stopped_s, 0.0) << "the table still turns 4 s after the e-stop";
    EXPECT_LE(stopped_s, 3.0);
    EXPECT_GE(dark_s, 0.0) << "a light is still on 4 s after the e-stop";
    EXPECT_LE(dark_s, 0.5);

    const CliResult r = scan->wait(60s);
    report_figure("estop_to_cli_exit_s", seconds_since(t0), "s");
    EXPECT_EQ(r.exit_code, 4) << r.describe();
    EXPECT_TRUE(mentions(r.err, "estop") || mentions(r.err, "e-stop")) << r.describe();
    EXPECT_LE(r.seconds, 45.0) << r.describe();
    expect_partial_scan_kept(sc, out, "e-stop");

    // Still pressed: Estop. Released: Fault (latched) until cleared.
    auto pressed = sc.status_json();
    ASSERT_TRUE(pressed) << pressed.status().message();
    EXPECT_EQ(pressed->value("state", ""), "estop") << pressed->dump();
    EXPECT_TRUE(has_fault(*pressed, "estop")) << pressed->dump();
    auto still = sim_status(sc.app->sim);
    ASSERT_TRUE(still);
    EXPECT_FALSE(still->any_light_output_on());
    EXPECT_LT(std::abs(still->velocity_deg_per_s), 1.0);

    ASSERT_TRUE(sc.app->ctl("fault gpio.estop off"));
    auto latched =
        sc.wait_status_json([](const nlohmann::json& j) { return j.value("state", "") == "fault"; }, 5s);
    ASSERT_TRUE(latched) << latched.status().message();
    EXPECT_TRUE(has_fault(*latched, "estop")) << latched->dump();
    const CliResult clear = sc.cli({"clear-fault"}, 20s);
    EXPECT_EQ(clear.exit_code, 0) << clear.describe();
    auto idle =
        sc.wait_status_json([](const nlohmann::json& j) { return j.value("state", "") == "idle"; }, 5s);
    ASSERT_TRUE(idle) << idle.status().message();
    EXPECT_EQ(idle->value("fault_bits", 1U), 0U) << idle->dump();

    expect_scan_completes(sc, tmp / "again");
}

TEST(E2eScan, DriveHeartbeatLossMidScanExitsIncompleteAndClearFaultIsRefusedWhileTheDriveIsSilent) {
    auto s = Scenario::start();
    ASSERT_TRUE(s) << s.status().message();
    const Scenario& sc = **s;
    TempDir tmp;
    const std::string out = tmp / "scan";
    auto scan = sc.spawn(
        {"scan", "--out", out, "--columns", "2048", "--speed", "60", "--no-home", "--timeout-s", "60"});
    ASSERT_TRUE(scan) << scan.status().message();
    ASSERT_TRUE(wait_table_turning(sc, 50.0, 20s)) << scan->err_so_far() << "\n" << sc.diagnostics();
    std::this_thread::sleep_for(1000ms);
    ASSERT_TRUE(scan->running()) << scan->wait(1s).describe();

    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_TRUE(sc.app->ctl("fault drive.heartbeat_stop"));
    const CliResult r = scan->wait(60s);
    report_figure("heartbeat_loss_to_cli_exit_s", seconds_since(t0), "s");
    EXPECT_EQ(r.exit_code, 4) << r.describe() << "\n" << sc.diagnostics();
    EXPECT_TRUE(mentions(r.err, "drive_heartbeat") || mentions(r.err, "heartbeat")) << r.describe();
    expect_partial_scan_kept(sc, out, "drive");

    auto fault = sc.status_json();
    ASSERT_TRUE(fault) << fault.status().message();
    EXPECT_EQ(fault->value("state", ""), "fault") << fault->dump();
    EXPECT_TRUE(has_fault(*fault, "drive_heartbeat")) << fault->dump();
    auto st = sim_status(sc.app->sim);
    ASSERT_TRUE(st);
    EXPECT_FALSE(st->any_light_output_on());

    // The drive stays silent: its cause is not gone, so clear-fault is
    // refused (fault-active, docs/firmware-state.md) after the daemon has
    // tried to bring the drive back (up to 6 s), and the fault stays.
    const CliResult refused = sc.cli({"clear-fault"}, 30s);
    EXPECT_EQ(refused.exit_code, 3) << refused.describe();
    EXPECT_TRUE(mentions(refused.err, "drive_heartbeat") || mentions(refused.err, "fault-active"))
        << refused.describe();
    report_figure("heartbeat_clear_fault_refused_after_s", refused.seconds, "s");
    auto after = sc.status_json();
    ASSERT_TRUE(after) << after.status().message();
    EXPECT_EQ(after->value("state", ""), "fault") << after->dump();
    EXPECT_TRUE(has_fault(*after, "drive_heartbeat")) << after->dump();

    // Restored: the simulator's catalogue has no way to restart a stopped
    // heartbeat (docs/simulation.md: `drive.heartbeat_stop` takes no
    // argument). If it learns `off`, the appliance must come back.
    if (!sc.app->ctl("fault drive.heartbeat_stop off")) {
        std::printf("[note] emask-sim cannot restore the drive heartbeat; restore not tested\n");
        return;
    }
    const auto t1 = std::chrono::steady_clock::now();
    CliResult last;
    while (seconds_since(t1) < 20.0) {
        last = sc.cli({"clear-fault"}, 30s);
        if (last.exit_code == 0) break;
        std::this_thread::sleep_for(500ms);
    }
    ASSERT_EQ(last.exit_code, 0) << last.describe();
    auto idle =
        sc.wait_status_json([](const nlohmann::json& j) { return j.value("state", "") == "idle"; }, 5s);
    ASSERT_TRUE(idle) << idle.status().message();
    expect_scan_completes(sc, tmp / "again");
}

}  // namespace
}  // namespace emask::e2e
