// Light controller scenarios (docs/testing-e2e.md): Modbus CRC errors at a
// rate the driver's retries absorb leave no fault and a scan completes; a
// controller that stops answering latches light_timeout, which `emask status`
// shows, `emask track --live` is refused with fault-active (exit 3), and
// `emask clear-fault` clears it once the controller answers again.
#include <gtest/gtest.h>

#include <thread>

#include "live_inputs.hpp"
#include "pulled_session.hpp"
#include "scenario.hpp"

namespace emask::e2e {
namespace {

using namespace std::chrono_literals;

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

bool has_fault(const nlohmann::json& status, const std::string& name) {
    const auto f = status.find("faults");
    if (f == status.end() || !f->is_array()) return false;
    for (const auto& n : *f)
        if (n.is_string() && n.get<std::string>() == name) return true;
    return false;
}

TEST(E2eModbus, CrcErrorsAtARateTheRetriesAbsorbLeaveNoFaultAndAScanCompletes) {
    auto s = Scenario::start();
    ASSERT_TRUE(s) << s.status().message();
    const Scenario& sc = **s;
    // 20 % of the replies corrupt: with 3 attempts per operation an operation
    // fails with p = 0.8 %, and light_timeout needs 3 failed in a row.
    ASSERT_TRUE(sc.app->ctl("fault modbus.crc_errors 20"));
    TempDir tmp;
    const std::string out = tmp / "scan";
    const CliResult r = sc.cli(
        {"scan", "--out", out, "--columns", "512", "--speed", "60", "--timeout-s", "60", "--json"}, 90s);
    ASSERT_EQ(r.exit_code, 0) << r.describe() << "\n" << sc.diagnostics();
    report_figure("modbus_crc20_scan_s", r.seconds, "s");
    auto pulled = check_pulled_session(out);
    ASSERT_TRUE(pulled) << pulled.status().message();
    EXPECT_TRUE(pulled->problems.empty()) << pulled->describe();
    EXPECT_TRUE(pulled->complete()) << pulled->incomplete_reason();
    EXPECT_TRUE(pulled->has("panorama.png"));
    auto st = sc.status_json();
    ASSERT_TRUE(st) << st.status().message();
    EXPECT_EQ(st->value("state", ""), "idle") << st->dump();
    EXPECT_EQ(st->value("fault_bits", 1U), 0U) << st->dump();
    ASSERT_TRUE(sc.app->ctl("fault modbus.crc_errors 0"));
}

TEST(E2eModbus, TimeoutLatchesLightTimeoutRefusesTrackLiveAndClearsOnceTheControllerAnswers) {
    auto inputs = live_inputs();
    ASSERT_TRUE(inputs) << inputs.status().message();
    auto s = Scenario::start();
    ASSERT_TRUE(s) << s.status().message();
    const Scenario& sc = **s;
    TempDir tmp;

    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_TRUE(sc.app->ctl("fault modbus.timeout on"));
    // 3 failed operations of 3 x 400 ms attempts (boards/sim/board.toml): ~7 s.
    auto latched = sc.wait_status_json([](const nlohmann::json& j) { return has_fault(j, "light_timeout"); },
                                       20s, 500ms);
    ASSERT_TRUE(latched) << latched.status().message() << "\n" << sc.diagnostics();
    report_figure("modbus_timeout_to_status_s", seconds_since(t0), "s");
    EXPECT_EQ(latched->value("state", ""), "fault") << latched->dump();
    EXPECT_NE(latched->value("fault_bits", 0U), 0U) << latched->dump();

    const std::string refused_out = tmp / "refused";
    const CliResult refused = sc.cli(track_live_args(*inputs, refused_out, 3.0), 60s);
    EXPECT_EQ(refused.exit_code, 3) << refused.describe();
    EXPECT_TRUE(mentions(refused.err, "fault-active") || mentions(refused.err, "light_timeout"))
        << refused.describe();

    const CliResult still = sc.cli({"clear-fault"}, 30s);
    EXPECT_EQ(still.exit_code, 3) << still.describe();
    EXPECT_TRUE(mentions(still.err, "light_timeout")) << still.describe();

    ASSERT_TRUE(sc.app->ctl("fault modbus.timeout off"));
    const auto t1 = std::chrono::steady_clock::now();
    CliResult clear;
    while (seconds_since(t1) < 15.0) {
        clear = sc.cli({"clear-fault"}, 30s);
        if (clear.exit_code == 0) break;
        EXPECT_EQ(clear.exit_code, 3) << clear.describe();  // refused while not yet healthy, nothing else
        std::this_thread::sleep_for(500ms);
    }
    ASSERT_EQ(clear.exit_code, 0) << "clear-fault still refused 15 s after the controller answers again\n"
                                  << clear.describe();
    report_figure("modbus_recovery_to_clear_s", seconds_since(t1), "s");
    auto idle =
        sc.wait_status_json([](const nlohmann::json& j) { return j.value("state", "") == "idle"; }, 5s);
    ASSERT_TRUE(idle) << idle.status().message();
    EXPECT_EQ(idle->value("fault_bits", 1U), 0U) << idle->dump();

    // Usable again: the command it refused now runs to its end.
    const std::string out = tmp / "live";
    const CliResult live = sc.cli(track_live_args(*inputs, out, 2.0), 90s);
    ASSERT_EQ(live.exit_code, 0) << live.describe() << "\n" << sc.diagnostics();
    auto session = check_pulled_session(out + "/session");
    ASSERT_TRUE(session) << session.status().message();
    EXPECT_TRUE(session->problems.empty()) << session->describe();
    EXPECT_TRUE(session->complete()) << session->incomplete_reason();
    EXPECT_TRUE(session->has("tracks.csv"));
}

}  // namespace
}  // namespace emask::e2e
