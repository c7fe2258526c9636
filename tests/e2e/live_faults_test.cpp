// Live tracking scenarios (docs/testing-e2e.md): `emask track --live` while
// the camera drops frames, while the USB cable is pulled and put back, and
// when emaskd is killed with SIGKILL. Each checks what the CLI recorded
// (latency.csv, tracks.csv, live-summary.json) against the simulator's truth
// (frames.jsonl: every frame's fate) and against the device's own session,
// so that a frame lost anywhere is either counted or shown to be on disk.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <thread>

#include "emask/drivers/clock.hpp"
#include "live_inputs.hpp"
#include "pulled_session.hpp"
#include "scenario.hpp"
#include "sim_truth.hpp"
#include "track_files.hpp"

namespace emask::e2e {
namespace {

using namespace std::chrono_literals;
using drivers::monotonic_now_us;
using firmware::daemon::testing::read_truth_frames;
using firmware::daemon::testing::TruthFrame;
using Frames = std::map<std::int64_t, TrackedFrame>;

drivers::Expected<nlohmann::json> read_json(const std::string& path) {
    const std::string text = read_text(path);
    auto j = nlohmann::json::parse(text, nullptr, false);
    if (text.empty() || j.is_discarded() || !j.is_object())
        return drivers::Status(drivers::StatusCode::kProtocol, path + ": not a JSON object");
    return j;
}

// Waits until OUT/latency.csv holds `rows` frames (the live path is running).
bool wait_latency_rows(const std::string& path, std::size_t rows, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
        const std::string text = read_text(path);
        if (static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) > rows) return true;
        std::this_thread::sleep_for(100ms);
    }
    return false;
}

// The host's tracks.csv numbers frames from the first frame with spots
// (frame = frame_seq − that frame's seq); with automatic seeds every frame
// has spots, so it is latency.csv's first row.
Frames host_frames_by_seq(const Frames& host, const std::vector<LatencyRow>& latency) {
    Frames out;
    if (latency.empty()) return out;
    const std::int64_t first = latency.front().frame_seq;
    for (const auto& [frame, f] : host) out[frame + first] = f;
    return out;
}

// Frames the host recorded agree spot for spot with the device's record of
// the same frame_seq. Returns the first disagreement ("" if none), counting
// frames the device does not have in `missing`.
std::string compare_spots(const Frames& host_by_seq, const Frames& device, std::size_t& missing) {
    missing = 0;
    std::string first;
    for (const auto& [seq, hf] : host_by_seq) {
        const auto d = device.find(seq);
        if (d == device.end()) {
            ++missing;
            if (first.empty())
                first = "frame_seq " + std::to_string(seq) + " is not in the device's tracks.csv";
            continue;
        }
        for (const auto& [id, spot] : hf.spots) {
            const auto ds = d->second.spots.find(id);
            const bool same = ds != d->second.spots.end() && ds->second.state == spot.state &&
                              std::abs(ds->second.x_px - spot.x_px) <= 1e-3 &&
                              std::abs(ds->second.y_px - spot.y_px) <= 1e-3;
            if (!same && first.empty())
                first = "frame_seq " + std::to_string(seq) + " spot " + std::to_string(id) +
                        " differs from the device's";
        }
    }
    return first;
}

struct LiveRun {
    nlohmann::json summary;
    std::vector<LatencyRow> latency;
    Frames host_by_seq;
};

// Reads what `track --live` left in `out`; a failed read is a test failure.
void read_live_run(const std::string& out, LiveRun& run) {
    auto summary = read_json(out + "/live-summary.json");
    ASSERT_TRUE(summary) << summary.status().message();
    run.summary = *summary;
    auto latency = read_latency_csv(out + "/latency.csv");
    ASSERT_TRUE(latency) << latency.status().message();
    run.latency = *latency;
    auto host = read_host_tracks_csv(out + "/tracks.csv");
    ASSERT_TRUE(host) << host.status().message();
    ASSERT_FALSE(host->empty()) << "no frame in " << out << "/tracks.csv";
    EXPECT_EQ(host->begin()->first, 0);
    run.host_by_seq = host_frames_by_seq(*host, run.latency);
    // tracks.csv has every frame latency.csv has (each has spots: auto seeds).
    std::set<std::int64_t> lat_seqs;
    for (const LatencyRow& r : run.latency) lat_seqs.insert(r.frame_seq);
    std::size_t not_in_tracks = 0;
    for (const std::int64_t seq : lat_seqs) not_in_tracks += run.host_by_seq.count(seq) == 0 ? 1 : 0;
    EXPECT_EQ(not_in_tracks, 0U) << "frames warped but not in tracks.csv";
    EXPECT_EQ(run.host_by_seq.size(), lat_seqs.size());
}

// The device's session in `dir` (pulled by the CLI): whole and identical to
// the device's blobs; returns its tracks.csv.
void check_device_session(const Scenario& s, const std::string& dir, std::uint32_t session_id,
                          bool want_complete, Frames& device) {
    auto pulled = check_pulled_session(dir);
    ASSERT_TRUE(pulled) << pulled.status().message();
    EXPECT_TRUE(pulled->problems.empty()) << pulled->describe();
    ASSERT_TRUE(pulled->has("tracks.csv")) << dir;
    if (pulled->has_metadata) {
        EXPECT_EQ(pulled->complete(), want_complete) << pulled->incomplete_reason();
    }
    auto c = s.host_client();
    ASSERT_TRUE(c) << c.status().message();
    const auto differ = compare_with_device(*c, session_id, dir, pulled->files);
    EXPECT_TRUE(differ.empty()) << differ.front();
    auto d = read_device_tracks_csv(dir + "/tracks.csv");
    ASSERT_TRUE(d) << d.status().message();
    device = std::move(*d);
}

TEST(E2eLive, CameraDropsAreCountedAsSkippedFramesAndTracksHoldEveryDeliveredFrame) {
    auto inputs = live_inputs();
    ASSERT_TRUE(inputs) << inputs.status().message();
    auto s = Scenario::start();
    ASSERT_TRUE(s) << s.status().message();
    const Scenario& sc = **s;
    ASSERT_TRUE(sc.app->ctl("fault camera.drop 10"));
    TempDir tmp;
    const std::string out = tmp / "live";
    const CliResult r = sc.cli(track_live_args(*inputs, out, 5.0), 90s);
    ASSERT_EQ(r.exit_code, 0) << r.describe() << "\n" << sc.diagnostics();
    LiveRun run;
    ASSERT_NO_FATAL_FAILURE(read_live_run(out, run));
    ASSERT_GE(run.latency.size(),
              100U);  // 5 s at 60 Hz less 10 % drops; a loaded machine's camera runs slower

    // The truth of the frames between the first and the last one the host got.
    const std::int64_t first = run.latency.front().frame_seq, last = run.latency.back().frame_seq;
    // The whole file: the drops before the first frame the host got count in
    // the device's total too. The span's frames are the ones of this camera
    // run (from a second before the first frame on).
    // The simulator appends frames.jsonl as frames happen: give it a moment
    // to reach the host's last frame.
    auto truth = read_truth_frames(sc.app->truth_dir(), 0);
    for (int i = 0;
         i < 30 && truth && (truth->empty() || static_cast<std::int64_t>(truth->back().seq) < last); ++i) {
        std::this_thread::sleep_for(100ms);
        truth = read_truth_frames(sc.app->truth_dir(), 0);
    }
    ASSERT_TRUE(truth) << truth.status().message();
    const std::int64_t run_from_us = run.latency.front().mid_exposure_us - 1'000'000;
    std::map<std::int64_t, const TruthFrame*> by_seq;
    std::size_t dropped_total = 0;
    for (const TruthFrame& f : *truth) {
        // Every frame of the run, whatever its scene: a frame the sensor
        // skipped (camera.drop) fired no strobe, so the simulator files its
        // truth under "scan" (no coaxial light in its exposure).
        dropped_total += f.delivered() ? 0 : 1;  // the fault's, and frames a busy simulator ran late on
        const auto seq = static_cast<std::int64_t>(f.seq);
        if (seq >= first && seq <= last && static_cast<std::int64_t>(f.mid_exposure_us) >= run_from_us)
            by_seq[seq] = &f;
    }
    std::string missing_seqs;
    for (std::int64_t seq = first; seq <= last && missing_seqs.size() < 200; ++seq)
        if (by_seq.count(seq) == 0) missing_seqs += " " + std::to_string(seq);
    ASSERT_EQ(by_seq.size(), static_cast<std::size_t>(last - first + 1))
        << "truth lacks frames of the run (" << first << ".." << last << "):" << missing_seqs
        << "; truth has " << truth->size() << " lines, the last seq "
        << (truth->empty() ? -1 : static_cast<long long>(truth->back().seq));
    std::set<std::int64_t> got;
    std::size_t time_mismatches = 0;
    for (const LatencyRow& row : run.latency) {
        got.insert(row.frame_seq);
        const auto t = by_seq.find(row.frame_seq);
        if (t == by_seq.end() || !t->second->delivered() ||
            static_cast<std::int64_t>(t->second->reported_mid_exposure_us) != row.mid_exposure_us)
            ++time_mismatches;
    }
    EXPECT_EQ(time_mismatches, 0U) << "host frames that are not the camera's delivered frame of that seq";
    std::size_t lost_in_range = 0, drop_fault_in_range = 0, delivered_not_got = 0;
    for (const auto& [seq, f] : by_seq) {
        if (!f->delivered()) {
            ++lost_in_range;
            drop_fault_in_range += f->fate == "drop-fault" ? 1 : 0;
        } else if (got.count(seq) == 0) {
            ++delivered_not_got;
        }
    }
    report_figure("camera_drop_frames_lost_in_run", static_cast<double>(lost_in_range), "frames");
    report_figure("camera_drop_fault_frames_in_run", static_cast<double>(drop_fault_in_range), "frames");
    const auto span = static_cast<double>(last - first + 1);
    // 10 % drops: the fault did act, and no more than it asked for (frames the
    // simulator ran late on are lost too, and counted below, but not here).
    EXPECT_GE(static_cast<double>(drop_fault_in_range), 0.04 * span);
    EXPECT_LE(static_cast<double>(drop_fault_in_range), 0.2 * span);

    // Every skipped frame is explained: the camera lost it, or the link
    // lost it (undelivered / incomplete, both counted).
    const auto skipped = run.summary.value("frames_skipped", -1LL);
    const auto undelivered = run.summary.value("undelivered", -1LL);
    const auto incomplete = run.summary.value("frames_incomplete", -1LL);
    EXPECT_EQ(skipped, static_cast<long long>(span) - static_cast<long long>(got.size()));
    EXPECT_EQ(skipped, static_cast<long long>(lost_in_range + delivered_not_got));
    EXPECT_GE(run.summary.value("frame_seq_gaps", -1LL), 1);
    EXPECT_LE(static_cast<long long>(delivered_not_got),
              std::max(undelivered, 0LL) + std::max(incomplete, 0LL))
        << "delivered frames the host never got, more than the link counted";
    const auto device_dropped = run.summary.value("device_dropped", -1LL);
    EXPECT_GE(device_dropped, static_cast<long long>(lost_in_range));
    EXPECT_LE(device_dropped, static_cast<long long>(dropped_total));
    EXPECT_EQ(run.summary.value("frames_recorded", -1LL), static_cast<long long>(got.size()));
    EXPECT_EQ(run.summary.value("frames", -1LL),
              static_cast<long long>(got.size()) + run.summary.value("frames_before_spots", -1LL));

    // The device recorded every delivered frame, and the host's agree with it.
    Frames device;
    ASSERT_NO_FATAL_FAILURE(
        check_device_session(sc, out + "/session", run.summary.value("session_id", 0U), true, device));
    std::size_t not_recorded = 0;
    for (const auto& [seq, f] : by_seq)
        if (f->delivered() && device.count(seq) == 0) ++not_recorded;
    EXPECT_EQ(not_recorded, 0U) << "delivered frames missing from the device's tracks.csv";
    std::size_t missing = 0;
    const std::string problem = compare_spots(run.host_by_seq, device, missing);
    EXPECT_TRUE(problem.empty()) << problem;
    EXPECT_EQ(missing, 0U);
}

TEST(E2eLive, HidUnplugAndReplugIsSurvivedCountedAndLosesNoRecordedFrame) {
    auto inputs = live_inputs();
    ASSERT_TRUE(inputs) << inputs.status().message();
    auto s = Scenario::start();
    ASSERT_TRUE(s) << s.status().message();
    const Scenario& sc = **s;
    TempDir tmp;
    const std::string out = tmp / "live";
    auto live = sc.spawn(track_live_args(*inputs, out, 8.0));
    ASSERT_TRUE(live) << live.status().message();
    ASSERT_TRUE(wait_latency_rows(out + "/latency.csv", 60, 30s)) << live->err_so_far() << "\n"
                                                                  << sc.diagnostics();

    const auto unplug_us = static_cast<std::int64_t>(monotonic_now_us());
    ASSERT_TRUE(sc.app->ctl("fault hid.unplug"));
    std::this_thread::sleep_for(1500ms);
    ASSERT_TRUE(live->running()) << "the CLI gave up on an unplug: " << live->wait(1s).describe();
    ASSERT_TRUE(sc.app->ctl("fault hid.replug"));
    const auto replug_us = static_cast<std::int64_t>(monotonic_now_us());

    const CliResult r = live->wait(60s);
    ASSERT_EQ(r.exit_code, 0) << r.describe() << "\n" << sc.diagnostics();
    LiveRun run;
    ASSERT_NO_FATAL_FAILURE(read_live_run(out, run));
    EXPECT_GE(run.summary.value("frame_seq_gaps", -1LL), 1);
    const auto skipped = run.summary.value("frames_skipped", -1LL);
    report_figure("unplug_frames_skipped", static_cast<double>(skipped), "frames");
    std::size_t before = 0, after = 0;
    for (const LatencyRow& row : run.latency) {
        before += row.received_us < unplug_us ? 1 : 0;
        after += row.received_us > replug_us ? 1 : 0;
    }
    std::size_t tracked_before = 0, tracked_after = 0;
    for (const LatencyRow& row : run.latency) {
        if (run.host_by_seq.count(row.frame_seq) == 0) continue;
        tracked_before += row.received_us < unplug_us ? 1 : 0;
        tracked_after += row.received_us > replug_us ? 1 : 0;
    }
    report_figure("unplug_host_frames_after_replug", static_cast<double>(after), "frames");
    EXPECT_GE(tracked_before, 50U) << "tracks.csv lacks the frames before the unplug";
    EXPECT_GE(tracked_after, 10U)
        << "tracks.csv lacks the frames after the replug (the CLI did not reconnect?)";
    EXPECT_EQ(tracked_before, before);
    EXPECT_EQ(tracked_after, after);

    // No recorded data lost: the device's session holds every frame the
    // camera delivered from its first to its last row, unplugged ones
    // included, and the host's frames are the device's.
    Frames device;
    ASSERT_NO_FATAL_FAILURE(
        check_device_session(sc, out + "/session", run.summary.value("session_id", 0U), true, device));
    ASSERT_GE(device.size(), 100U);
    // The camera's real rate on this (loaded) machine, from the device's record.
    const double rate_hz =
        static_cast<double>(device.size() - 1) * 1e6 /
        static_cast<double>(device.rbegin()->second.mid_exposure_us - device.begin()->second.mid_exposure_us);
    report_figure("unplug_camera_rate_hz", rate_hz, "Hz");
    const double unplugged_s = static_cast<double>(replug_us - unplug_us) / 1e6;
    EXPECT_GE(static_cast<double>(skipped), 0.8 * rate_hz * unplugged_s);  // every unplugged frame is a gap
    auto truth = read_truth_frames(
        sc.app->truth_dir(),
        static_cast<drivers::MonotonicUs>(device.begin()->second.mid_exposure_us - 1'000'000));
    ASSERT_TRUE(truth) << truth.status().message();
    std::set<std::int64_t> recorded_times;
    for (const auto& [seq, f] : device) recorded_times.insert(f.mid_exposure_us);
    std::size_t delivered = 0, missing_on_device = 0, while_unplugged = 0;
    const std::int64_t t_first = *recorded_times.begin(), t_last = *recorded_times.rbegin();
    for (const TruthFrame& f : *truth) {
        const auto t = static_cast<std::int64_t>(f.reported_mid_exposure_us);
        if (f.scene != "tracking" || t < t_first || t > t_last) continue;
        if (f.delivered()) {
            ++delivered;
            missing_on_device += recorded_times.count(t) == 0 ? 1 : 0;
        }
        if (recorded_times.count(t) != 0 && t > unplug_us && t < replug_us) ++while_unplugged;
    }
    // The frames the camera delivered that the host did not get all fall
    // between the unplug and 5 s after the replug (the reconnection); the
    // rest of the skipped frames are the camera's own losses (truth fates).
    std::set<std::int64_t> host_times;
    for (const LatencyRow& row : run.latency) host_times.insert(row.mid_exposure_us);
    std::size_t not_got_outside_window = 0, not_got_in_window = 0;
    for (const TruthFrame& f : *truth) {
        const auto t = static_cast<std::int64_t>(f.reported_mid_exposure_us);
        if (f.scene != "tracking" || !f.delivered() || t < *host_times.begin() || t > *host_times.rbegin())
            continue;
        if (host_times.count(t) != 0) continue;
        const bool in_window = t > unplug_us - 500'000 && t < replug_us + 5'000'000;
        ++(in_window ? not_got_in_window : not_got_outside_window);
    }
    report_figure("unplug_delivered_frames_the_host_missed", static_cast<double>(not_got_in_window),
                  "frames");
    EXPECT_EQ(not_got_outside_window, 0U) << "the host missed delivered frames away from the unplug";
    report_figure("unplug_device_frames_while_unplugged", static_cast<double>(while_unplugged), "frames");
    EXPECT_EQ(missing_on_device, 0U) << "of " << delivered << " delivered frames";
    EXPECT_GE(static_cast<double>(while_unplugged), 0.5 * rate_hz * unplugged_s);  // the camera ran
    std::size_t delivered_while_unplugged = 0;
    for (const TruthFrame& f : *truth) {
        const auto t = static_cast<std::int64_t>(f.reported_mid_exposure_us);
        delivered_while_unplugged +=
            f.scene == "tracking" && f.delivered() && t > unplug_us && t < replug_us ? 1 : 0;
    }
    EXPECT_EQ(while_unplugged, delivered_while_unplugged);
    std::size_t missing = 0;
    const std::string problem = compare_spots(run.host_by_seq, device, missing);
    EXPECT_TRUE(problem.empty()) << problem;
    EXPECT_EQ(missing, 0U);
}

TEST(E2eLive, Kill9OfTheDaemonEndsTheCliWithLinkLostKeepsItsFilesAndLeavesAPullableIncompleteSession) {
    auto inputs = live_inputs();
    ASSERT_TRUE(inputs) << inputs.status().message();
    auto s = Scenario::start();
    ASSERT_TRUE(s) << s.status().message();
    Scenario& sc = **s;
    TempDir tmp;
    const std::string out = tmp / "live";
    auto live = sc.spawn(track_live_args(*inputs, out, 30.0));
    ASSERT_TRUE(live) << live.status().message();
    ASSERT_TRUE(wait_latency_rows(out + "/latency.csv", 150, 30s)) << live->err_so_far() << "\n"
                                                                   << sc.diagnostics();

    const auto kill_us = static_cast<std::int64_t>(monotonic_now_us());
    const auto t0 = std::chrono::steady_clock::now();
    sc.app->daemon->kill9();
    const CliResult r = live->wait(40s);
    const double exit_after_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    report_figure("kill9_to_cli_exit_s", exit_after_s, "s");
    EXPECT_FALSE(r.timed_out) << r.describe();
    EXPECT_TRUE(r.exit_code == 1 || r.exit_code == 4) << r.describe();
    EXPECT_LE(exit_after_s, 15.0) << r.describe();
    EXPECT_TRUE(mentions(r.err, "link") || mentions(r.err, "gone") || mentions(r.err, "disconnect") ||
                mentions(r.err, "lost"))
        << r.describe();

    // What it recorded is kept and flushed.
    LiveRun run;
    ASSERT_NO_FATAL_FAILURE(read_live_run(out, run));
    std::size_t before_kill = 0;
    for (const LatencyRow& row : run.latency) before_kill += row.received_us < kill_us ? 1 : 0;
    EXPECT_GE(before_kill, 150U);
    EXPECT_EQ(before_kill, run.latency.size());  // nothing can arrive after the kill
    EXPECT_EQ(run.summary.value("frames_recorded", -1LL), static_cast<long long>(run.latency.size()));
    EXPECT_EQ(run.summary.value("frames", -1LL),
              static_cast<long long>(run.latency.size()) + run.summary.value("frames_before_spots", -1LL));
    EXPECT_EQ(run.summary.value("session_complete", true), false) << run.summary.dump();

    // The restarted daemon lists the session incomplete; the CLI pulls it,
    // and the device kept every frame streamed more than 1 s before the kill.
    ASSERT_TRUE(sc.restart_daemon()) << sc.diagnostics();
    const std::uint32_t id = run.summary.value("session_id", 0U);
    ASSERT_NE(id, 0U) << run.summary.dump();
    const CliResult list = sc.cli({"sessions", "list", "--json"}, 20s);
    ASSERT_EQ(list.exit_code, 0) << list.describe();
    auto sessions = nlohmann::json::parse(list.out, nullptr, false);
    ASSERT_TRUE(sessions.is_array()) << list.out;
    const nlohmann::json* entry = nullptr;
    for (const auto& e : sessions)
        if (e.value("session_id", 0U) == id) entry = &e;
    ASSERT_NE(entry, nullptr) << "session " << id << " not listed: " << list.out;
    EXPECT_EQ(entry->value("complete", true), false);
    EXPECT_EQ(entry->value("kind", ""), "track");

    const std::string pulled_dir = tmp / "pulled";
    const CliResult pull = sc.cli({"sessions", "pull", std::to_string(id), "--out", pulled_dir}, 60s);
    EXPECT_TRUE(pull.exit_code == 0 || pull.exit_code == 4) << pull.describe();
    Frames device;
    ASSERT_NO_FATAL_FAILURE(check_device_session(sc, pulled_dir, id, false, device));
    Frames settled;
    for (const LatencyRow& row : run.latency)
        if (row.received_us + 1'000'000 < kill_us && run.host_by_seq.count(row.frame_seq) != 0)
            settled[row.frame_seq] = run.host_by_seq.at(row.frame_seq);
    ASSERT_GE(settled.size(), 90U);
    std::size_t missing = 0;
    const std::string problem = compare_spots(settled, device, missing);
    report_figure("kill9_device_frames_recorded", static_cast<double>(device.size()), "frames");
    EXPECT_EQ(missing, 0U) << problem;
    EXPECT_TRUE(problem.empty()) << problem;
}

}  // namespace
}  // namespace emask::e2e
