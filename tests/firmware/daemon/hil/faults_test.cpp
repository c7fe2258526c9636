// Faults of the simulated world (sim ctl `fault ...`) reach emaskd the way
// real ones would, and the daemon reacts as docs/firmware.md says: the
// e-stop stops the table and the lights, a lost drive heartbeat or light
// controller latches its fault, dropped camera frames leave masked columns,
// an unplugged host loses nothing on disk, and a crash leaves a readable,
// incomplete session.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include "hil_steps.hpp"
#include "image.hpp"
#include "json_util.hpp"
#include "panorama_compare.hpp"
#include "sim_status.hpp"
#include "tracking_check.hpp"

namespace emask::firmware::daemon::testing {
namespace {

namespace ph = protocol::hid;
using drivers::monotonic_now_us;

double seconds_since(drivers::MonotonicUs t0) { return static_cast<double>(monotonic_now_us() - t0) / 1e6; }

TEST(EmaskdHilFaults, EstopMidScanStopsTheTableAndTheLightsAndKeepsTheSession) {
    auto app = Appliance::start({});
    ASSERT_TRUE(app) << app.status().message();
    DeviceClient& c = *(*app)->client;
    auto session = start_scan(c, 2048, 60000);
    ASSERT_TRUE(session) << session.status().message() << "\n" << (*app)->diagnostics();
    auto capturing = wait_capturing(c);
    ASSERT_TRUE(capturing) << capturing.status().message() << "\n" << (*app)->diagnostics();
    auto before = sim_status((*app)->sim);
    ASSERT_TRUE(before) << before.status().message();
    EXPECT_GT(std::abs(before->velocity_deg_per_s), 30.0);

    const auto t0 = monotonic_now_us();
    ASSERT_TRUE((*app)->ctl("fault gpio.estop on"));
    auto estop = wait_state(c, ph::DaemonState::kEstop, 1s);
    ASSERT_TRUE(estop) << estop.status().message() << "\n" << (*app)->diagnostics();
    report_figure("estop_to_status_ms", seconds_since(t0) * 1000.0, "ms");
    EXPECT_NE(estop->fault_bits & ph::fault::kEstop, 0U) << describe(*estop);

    // The table ramps down (quick stop) and every light goes dark.
    double stopped_s = -1, dark_s = -1;
    while (seconds_since(t0) < 4.0 && (stopped_s < 0 || dark_s < 0)) {
        auto s = sim_status((*app)->sim);
        ASSERT_TRUE(s) << s.status().message();
        if (stopped_s < 0 && std::abs(s->velocity_deg_per_s) < 1.0) stopped_s = seconds_since(t0);
        if (dark_s < 0 && !s->any_light_output_on()) dark_s = seconds_since(t0);
        c.pump(20ms);
    }
    report_figure("estop_table_below_1dps_s", stopped_s, "s");
    report_figure("estop_lights_dark_s", dark_s, "s");
    EXPECT_GE(stopped_s, 0.0) << "the table still turns 4 s after the e-stop";
    EXPECT_LE(stopped_s, 3.0);  // 60 deg/s at the drive's quick-stop deceleration, with margin
    EXPECT_GE(dark_s, 0.0) << "a light is still on 4 s after the e-stop";
    EXPECT_LE(dark_s, 0.5);
    c.pump(500ms);
    auto still = sim_status((*app)->sim);
    ASSERT_TRUE(still);
    EXPECT_FALSE(still->any_light_output_on());
    EXPECT_LT(std::abs(still->velocity_deg_per_s), 1.0);

    auto entry = wait_session(c, *session, 10s);
    ASSERT_TRUE(entry) << entry.status().message() << "\n" << (*app)->diagnostics();
    EXPECT_FALSE(entry->complete);
    auto fetched = fetch_session(c, *session, 60s);
    ASSERT_TRUE(fetched) << fetched.status().message();
    EXPECT_EQ(fetched->metadata.value("complete", true), false);
    // The daemon's own measure of its reaction: from the e-stop edge's kernel
    // timestamp to the light power lines cut and the quick stop on the bus.
    const long long reaction_us = fetched->metadata.value("estop_reaction_us", -1LL);
    report_figure("estop_reaction_ms", static_cast<double>(reaction_us) / 1000.0, "ms");
    EXPECT_GE(reaction_us, 0);
    EXPECT_LE(reaction_us, 20'000);  // limits.estop_reaction_ms

    // Release: Fault (latched) until clear-fault, then Idle.
    ASSERT_TRUE((*app)->ctl("fault gpio.estop off"));
    auto fault = wait_state(c, ph::DaemonState::kFault, 2s);
    ASSERT_TRUE(fault) << fault.status().message();
    auto refused = c.command(ph::StartScan{2048, 60000, 0}, within(2s));
    ASSERT_TRUE(refused);
    EXPECT_EQ(refused->result, ph::ResultCode::kFaultActive);
    auto clear = c.command(ph::ClearFault{0}, within(6s));
    ASSERT_TRUE(clear) << clear.status().message();
    EXPECT_EQ(clear->result, ph::ResultCode::kOk);
    auto idle = wait_state(c, ph::DaemonState::kIdle, 6s);
    ASSERT_TRUE(idle) << idle.status().message() << "\n" << (*app)->diagnostics();
    EXPECT_EQ(idle->fault_bits, 0U) << describe(*idle);
}

TEST(EmaskdHilFaults, DriveHeartbeatLossMidScanLatchesItsFault) {
    auto app = Appliance::start({});
    ASSERT_TRUE(app) << app.status().message();
    DeviceClient& c = *(*app)->client;
    auto session = start_scan(c, 2048, 60000);
    ASSERT_TRUE(session) << session.status().message();
    ASSERT_TRUE(wait_capturing(c)) << (*app)->diagnostics();
    const auto t0 = monotonic_now_us();
    ASSERT_TRUE((*app)->ctl("fault drive.heartbeat_stop"));
    auto fault = c.wait_status(
        [](const ph::Status& s) { return (s.fault_bits & ph::fault::kDriveHeartbeat) != 0; }, 3s);
    ASSERT_TRUE(fault) << fault.status().message() << "\n" << (*app)->diagnostics();
    report_figure("heartbeat_loss_to_fault_ms", seconds_since(t0) * 1000.0, "ms");
    EXPECT_EQ(fault->state, ph::DaemonState::kFault) << describe(*fault);
    auto entry = wait_session(c, *session, 10s);
    ASSERT_TRUE(entry) << entry.status().message() << "\n" << (*app)->diagnostics();
    EXPECT_FALSE(entry->complete);
    auto meta = c.fetch_blob(*session, "metadata.json", 10s);
    ASSERT_TRUE(meta) << meta.status().message();
    auto j = parse_json_bytes(*meta);
    ASSERT_TRUE(j) << j.status().message();
    EXPECT_EQ(j->value("complete", true), false);
    // The drive keeps its heartbeat off: clear-fault may answer either way,
    // but the daemon must not settle in Idle with a silent drive.
    auto clear = c.command(ph::ClearFault{ph::fault::kDriveHeartbeat}, within(8s));
    ASSERT_TRUE(clear) << clear.status().message();
    EXPECT_TRUE(clear->result == ph::ResultCode::kOk || clear->result == ph::ResultCode::kFaultActive)
        << ph::to_string(clear->result);
    c.pump(3000ms);
    ASSERT_TRUE(c.last_status());
    EXPECT_NE(c.last_status()->fault_bits & ph::fault::kDriveHeartbeat, 0U) << describe(*c.last_status());
    EXPECT_EQ(c.last_status()->state, ph::DaemonState::kFault) << describe(*c.last_status());
}

TEST(EmaskdHilFaults, LightControllerTimeoutLatchesAndClearsOnceItAnswersAgain) {
    auto app = Appliance::start({});
    ASSERT_TRUE(app) << app.status().message();
    DeviceClient& c = *(*app)->client;
    const auto t0 = monotonic_now_us();
    ASSERT_TRUE((*app)->ctl("fault modbus.timeout on"));
    auto latched =
        c.wait_status([](const ph::Status& s) { return (s.fault_bits & ph::fault::kLightTimeout) != 0; },
                      // 3 failed operations of 3 x 400 ms attempts (boards/sim/board.toml)
                      // between feeds and status polls: about 7 s.
                      15s);
    ASSERT_TRUE(latched) << latched.status().message() << "\n" << (*app)->diagnostics();
    report_figure("modbus_timeout_to_fault_ms", seconds_since(t0) * 1000.0, "ms");
    EXPECT_EQ(latched->state, ph::DaemonState::kFault) << describe(*latched);
    auto active = c.command(ph::ClearFault{0}, within(3s));
    ASSERT_TRUE(active) << active.status().message();
    EXPECT_EQ(active->result, ph::ResultCode::kFaultActive);
    auto refused = c.command(tracking_request(), within(2s));
    ASSERT_TRUE(refused);
    EXPECT_EQ(refused->result, ph::ResultCode::kFaultActive);

    ASSERT_TRUE((*app)->ctl("fault modbus.timeout off"));
    const auto t1 = monotonic_now_us();
    ph::ResultCode last = ph::ResultCode::kFaultActive;
    while (last != ph::ResultCode::kOk && seconds_since(t1) < 10.0) {
        c.pump(500ms);
        auto r = c.command(ph::ClearFault{0}, within(3s));
        ASSERT_TRUE(r) << r.status().message();
        last = r->result;
    }
    ASSERT_EQ(last, ph::ResultCode::kOk)
        << "clear-fault still refused 10 s after the controller answers again\n"
        << (*app)->diagnostics();
    report_figure("modbus_recovery_to_clear_s", seconds_since(t1), "s");
    auto idle = wait_state(c, ph::DaemonState::kIdle, 2s);
    ASSERT_TRUE(idle) << idle.status().message();
    EXPECT_EQ(idle->fault_bits, 0U) << describe(*idle);
}

TEST(EmaskdHilFaults, DroppedCameraFramesLeaveMaskedColumnsThatTheMetadataCounts) {
    auto app = Appliance::start({});
    ASSERT_TRUE(app) << app.status().message();
    DeviceClient& c = *(*app)->client;
    auto session = start_scan(c, 2048, 60000);
    ASSERT_TRUE(session) << session.status().message();
    ASSERT_TRUE(wait_capturing(c)) << (*app)->diagnostics();
    const std::uint32_t dropped_before = c.last_status()->dropped_frame_count;
    ASSERT_TRUE((*app)->ctl("fault camera.drop 20"));
    auto end = c.wait_status(
        [](const ph::Status& s) {
            return s.state == ph::DaemonState::kIdle || s.state == ph::DaemonState::kFault;
        },
        60s);
    ASSERT_TRUE(end) << end.status().message() << "\n" << (*app)->diagnostics();
    ASSERT_EQ(end->state, ph::DaemonState::kIdle) << describe(*end) << "\n" << (*app)->diagnostics();
    const std::uint32_t dropped = end->dropped_frame_count - dropped_before;
    report_figure("camera_drop_frames_dropped", dropped, "frames");
    EXPECT_GE(dropped, 20U);  // ~20 % of the ~300 frames after the fault
    EXPECT_LE(dropped, 200U);

    auto entry = wait_session(c, *session, 10s, [](const ph::SessionEntry& e) { return e.complete; });
    ASSERT_TRUE(entry) << entry.status().message();
    auto fetched = fetch_session(c, *session, 60s);
    ASSERT_TRUE(fetched) << fetched.status().message();
    auto mask = decode_png8(fetched->files["panorama_mask.png"]);
    ASSERT_TRUE(mask) << mask.status().message();
    const std::vector<bool> filled = filled_columns(*mask);
    const auto void_columns = static_cast<double>(std::count(filled.begin(), filled.end(), false));
    report_figure("camera_drop_void_columns", void_columns, "columns");
    const nlohmann::json* meta_void = find_key(fetched->metadata, "columns_void");
    ASSERT_NE(meta_void, nullptr);
    EXPECT_EQ(meta_void->get<double>(), void_columns);
    EXPECT_LE(void_columns, 2048 * 0.3);
    // Void columns are black in the panorama: masked, not made up.
    auto pano = decode_png8(fetched->files["panorama.png"]);
    ASSERT_TRUE(pano);
    std::size_t lit_void = 0;
    for (std::uint32_t k = 0; k < pano->width; ++k)
        if (!filled[k])
            for (std::uint32_t y = 0; y < pano->height; ++y) lit_void += pano->at(k, y)[0] != 0 ? 1 : 0;
    EXPECT_EQ(lit_void, 0U);
}

TEST(EmaskdHilFaults, UnpluggedHostLosesNoRecordedFrames) {
    auto app = Appliance::start({});
    ASSERT_TRUE(app) << app.status().message();
    DeviceClient& c = *(*app)->client;
    auto session = start_tracking(c, tracking_request(64));
    ASSERT_TRUE(session) << session.status().message();
    c.pump(1000ms);
    const auto unplug_us = monotonic_now_us();
    ASSERT_TRUE((*app)->ctl("fault hid.unplug"));
    c.pump(2000ms);
    ASSERT_TRUE((*app)->ctl("fault hid.replug"));
    const auto replug_us = monotonic_now_us();
    auto back = c.wait_status([](const ph::Status& s) { return s.state == ph::DaemonState::kTracking; }, 5s);
    ASSERT_TRUE(back) << back.status().message() << "\n" << (*app)->diagnostics();
    report_figure("hid_replug_to_status_ms", seconds_since(replug_us) * 1000.0, "ms");
    c.pump(500ms);
    auto stop = c.command(ph::Stop{}, within(3s));
    ASSERT_TRUE(stop) << stop.status().message();
    ASSERT_TRUE(wait_state(c, ph::DaemonState::kIdle, 5s));
    const auto streamed = c.take_frames();
    EXPECT_GT(c.counters().link_errors, 0U);  // the host did see the cable go

    auto entry = wait_session(c, *session, 10s, [](const ph::SessionEntry& e) { return e.complete; });
    ASSERT_TRUE(entry) << entry.status().message();
    auto csv = c.fetch_blob(*session, "tracks.csv", 60s);
    ASSERT_TRUE(csv) << csv.status().message();
    auto recorded = check_recorded_tracks(as_text(*csv), streamed);
    ASSERT_TRUE(recorded) << recorded.status().message();
    EXPECT_EQ(recorded->spot_mismatches, 0U) << recorded->first_problem;
    ASSERT_GE(recorded->mid_exposure_us.size(), 100U);

    // Every frame the camera delivered between the first and the last
    // recorded one is recorded, the unplugged seconds included.
    auto truth = read_truth_frames((*app)->truth_dir(), recorded->mid_exposure_us.front() - 100'000);
    ASSERT_TRUE(truth) << truth.status().message();
    const std::set<std::uint64_t> have(recorded->mid_exposure_us.begin(), recorded->mid_exposure_us.end());
    std::size_t delivered = 0, missing = 0, while_unplugged = 0;
    for (const TruthFrame& f : *truth) {
        const auto t = f.reported_mid_exposure_us;
        if (t < recorded->mid_exposure_us.front() || t > recorded->mid_exposure_us.back()) continue;
        if (f.delivered()) {
            ++delivered;
            missing += have.count(t) == 0 ? 1 : 0;
        }
        if (have.count(t) != 0 && t > unplug_us && t < replug_us) ++while_unplugged;
    }
    report_figure("unplug_frames_recorded_while_unplugged", static_cast<double>(while_unplugged), "frames");
    EXPECT_EQ(missing, 0U) << "of " << delivered << " delivered frames";
    EXPECT_GE(while_unplugged, 60U);  // 2 s at 60 Hz, minus what a loaded machine drops
    EXPECT_LE(while_unplugged, 130U);
}

TEST(EmaskdHilFaults, Kill9MidTrackingLeavesAnIncompleteReadableSession) {
    auto app = Appliance::start({});
    ASSERT_TRUE(app) << app.status().message();
    DeviceClient& c = *(*app)->client;
    auto session = start_tracking(c, tracking_request(64));
    ASSERT_TRUE(session) << session.status().message();
    c.pump(2000ms);
    const auto kill_us = monotonic_now_us();
    (*app)->daemon->kill9();
    const auto streamed = c.take_frames();
    ASSERT_GE(streamed.size(), 60U);

    // The light controller's own watchdog switches the lights off without the
    // daemon: [modbus].watchdog_ms (2.5 s on the simulated board) after the
    // last feed.
    double dark_s = -1;
    while (seconds_since(kill_us) < 6.0 && dark_s < 0) {
        auto s = sim_status((*app)->sim);
        ASSERT_TRUE(s) << s.status().message();
        if (!s->any_light_output_on()) dark_s = seconds_since(kill_us);
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    report_figure("kill9_lights_dark_s", dark_s, "s");
    EXPECT_GE(dark_s, 0.0);
    EXPECT_LE(dark_s, 3.5);

    auto restarted = (*app)->restart_daemon();
    ASSERT_TRUE(restarted) << restarted.message();
    auto entry = wait_session(c, *session, 10s);
    ASSERT_TRUE(entry) << entry.status().message() << "\n" << (*app)->diagnostics();
    EXPECT_FALSE(entry->complete);
    EXPECT_EQ(entry->kind, ph::SessionKind::kTrack);
    auto csv = c.fetch_blob(*session, "tracks.csv", 30s);
    ASSERT_TRUE(csv) << csv.status().message();  // the transfer's CRC-32 verified it
    // Every frame streamed more than 1 s before the kill is on disk; the CSV
    // parses and agrees with what was streamed.
    std::vector<AssembledFrame> settled;
    for (const AssembledFrame& f : streamed)
        if (f.received_us + 1'000'000 < kill_us) settled.push_back(f);
    auto recorded = check_recorded_tracks(as_text(*csv), settled);
    ASSERT_TRUE(recorded) << recorded.status().message();
    EXPECT_EQ(recorded->streamed_frames_missing, 0U) << recorded->first_problem;
    EXPECT_EQ(recorded->spot_mismatches, 0U) << recorded->first_problem;
    report_figure("kill9_frames_recorded", static_cast<double>(recorded->mid_exposure_us.size()), "frames");
    EXPECT_GE(recorded->mid_exposure_us.size(), settled.size() * 9 / 10);
    EXPECT_LE(recorded->mid_exposure_us.size(), streamed.size() + 60);
}

}  // namespace
}  // namespace emask::firmware::daemon::testing
