// emaskd's peak resident memory (VmHWM) during tracking and during a full
// 2048-column scan: the SBC budget is 64 MB for tracking and 150 MB for a
// scan. Tracking runs first, so the first figure is tracking's own peak.
#include <gtest/gtest.h>

#include "hil_steps.hpp"

namespace emask::firmware::daemon::testing {
namespace {

namespace ph = protocol::hid;

// Pumps the link and samples the daemon's memory every 100 ms until `done`.
drivers::Expected<ph::Status> pump_sampling(Appliance& app, std::chrono::milliseconds timeout,
                                            const std::function<bool(const ph::Status&)>& done) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    for (;;) {
        app.daemon->sample_rss();
        auto s = app.client->wait_status(done, 100ms);
        if (s) return s;
        if (std::chrono::steady_clock::now() > end) return s.status();
    }
}

TEST(EmaskdHilMemory, PeakResidentSetStaysWithinTheBudgets) {
    auto app = Appliance::start({});
    ASSERT_TRUE(app) << app.status().message();
    Appliance& a = **app;
    const double idle_mb = static_cast<double>(a.daemon->sample_rss()) / 1024.0;
    report_figure("rss_peak_idle_mb", idle_mb, "MB");

    auto tracking = start_tracking(*a.client, tracking_request(64));
    ASSERT_TRUE(tracking) << tracking.status().message();
    (void)pump_sampling(a, 4000ms, [](const ph::Status&) { return false; });
    auto stop = a.client->command(ph::Stop{}, within(2s));
    ASSERT_TRUE(stop) << stop.status().message();
    ASSERT_TRUE(pump_sampling(a, 5s, [](const ph::Status& s) { return s.state == ph::DaemonState::kIdle; }));
    const double tracking_mb = static_cast<double>(a.daemon->sample_rss()) / 1024.0;
    report_figure("rss_peak_tracking_mb", tracking_mb, "MB");
    EXPECT_LE(tracking_mb, 64.0);
    EXPECT_GE(tracking_mb, idle_mb);

    // Let the tracking session be written first: this test measures memory,
    // not back-to-back sessions.
    ASSERT_TRUE(
        wait_session(*a.client, *tracking, 10s, [](const ph::SessionEntry& e) { return e.complete; }));
    auto scan = start_scan(*a.client, 2048, 60000);
    ASSERT_TRUE(scan) << scan.status().message();
    auto end = pump_sampling(a, 60s, [](const ph::Status& s) {
        return s.state == ph::DaemonState::kIdle || s.state == ph::DaemonState::kFault;
    });
    ASSERT_TRUE(end) << end.status().message() << "\n" << a.diagnostics();
    EXPECT_EQ(end->state, ph::DaemonState::kIdle) << describe(*end);
    a.client->pump(1000ms);  // the storage thread encodes and writes the PNGs after the scan
    const double scan_mb = static_cast<double>(a.daemon->sample_rss()) / 1024.0;
    report_figure("rss_peak_scan_mb", scan_mb, "MB");
    EXPECT_LE(scan_mb, 150.0);
    // A 2048 x 1088 panorama is held at least once (2.2 MB mono).
    EXPECT_GE(scan_mb, tracking_mb);
    EXPECT_GT(scan_mb, idle_mb + 2.0);
}

}  // namespace
}  // namespace emask::firmware::daemon::testing
