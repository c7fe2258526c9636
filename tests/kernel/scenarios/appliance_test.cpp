// Tier 3, the whole appliance on real kernel drivers (docs/testing.md):
// emask-sim (lights, GPIO, and the virtual CiA 402 drive on vcan0) and the
// real emaskd on boards/sim-kernel (socketcan:vcan0, hidg:/dev/hidg0,
// v4l2:/dev/video0 on vivid), driven from the host side through the real
// `emask` CLI and DeviceClient over hidapi, i.e. usbhid and hidraw on
// dummy_hcd. One appliance serves the whole suite (booting one costs the
// emulated guest tens of seconds); every test leaves it Idle, fault-free.
//   - devices/status: the appliance is found by VID:PID with its serial;
//   - a full scan session, pulled and verified over the real USB stack;
//   - a tracking session: CentroidFrames stream over hidraw, in sequence,
//     and the device's session holds every frame the host got;
//   - CAN fault: vcan0 is taken down mid-scan; the daemon latches the
//     drive fault and ends the scan incomplete with its data kept; with the
//     bus back, clear-fault returns it to Idle;
//   - USB disconnect: the UDC is unbound and bound again during tracking;
//     the host reconnects, the gap is counted, the device recorded all;
//   - malformed output reports written to the device get their answer and
//     leave the daemon Idle.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

#include "emask/drivers/clock.hpp"
#include "emask/protocol/hid/hid.hpp"
#include "kernel_guest.hpp"
#include "pulled_session.hpp"
#include "scenario.hpp"
#include "track_files.hpp"

namespace emask::kernel {
namespace {

using namespace std::chrono_literals;
namespace ph = protocol::hid;
using e2e::CliResult;
using e2e::Scenario;

constexpr char kUdc[] = "dummy_udc.0";
constexpr char kGadgetUdc[] = "/sys/kernel/config/usb_gadget/emask/UDC";

std::string work_dir() {
    const char* d = std::getenv("EMASK_KERNEL_WORK");
    return d != nullptr && *d != '\0' ? d : "/tmp/emask-kernel";
}

class KernelAppliance : public testing::Test {
protected:
    static void SetUpTestSuite() {
        e2e::ApplianceOptions o;
        o.board = EMASK_KERNEL_BOARD_FILE;
        o.host_url = "hidapi:1209:e4a5:" + kernel_serial();
        // Everything runs under emulation here: the longest waits of any tier.
        o.sim_ready_timeout = 90s;
        o.connect_timeout = 60s;
        o.idle_timeout = 90s;
        auto s = Scenario::start(o);
        if (!s) {
            start_error_ = new std::string(s.status().message());
            return;
        }
        scenario_ = s->release();
    }
    static void TearDownTestSuite() {
        delete scenario_;
        scenario_ = nullptr;
        delete start_error_;
        start_error_ = nullptr;
    }
    void SetUp() override {
        if (scenario_ == nullptr) GTEST_FAIL() << "the appliance did not start: " << *start_error_;
        std::filesystem::create_directories(work_dir());
    }
    // Every test leaves the appliance Idle and fault-free.
    void TearDown() override {
        if (scenario_ == nullptr) return;
        // Through an in-process client: under emulation every `emask` run
        // spends seconds loading its libraries over 9p.
        auto c = s().host_client(60s);
        ASSERT_TRUE(c) << c.status().message();
        auto idle = c->wait_status(
            [](const ph::Status& st) { return st.state == ph::DaemonState::kIdle && st.fault_bits == 0; },
            30s);
        EXPECT_TRUE(idle) << "the appliance is not Idle after the test: " << idle.status().message() << "\n"
                          << s().diagnostics();
    }
    static const Scenario& s() { return *scenario_; }
    static std::string fresh_dir(const std::string& name) {
        const std::string d = work_dir() + "/" + name;
        std::filesystem::remove_all(d);
        return d;
    }

private:
    static Scenario* scenario_;
    static std::string* start_error_;
};
Scenario* KernelAppliance::scenario_ = nullptr;
std::string* KernelAppliance::start_error_ = nullptr;

// The newest session of `emask sessions list --json`.
nlohmann::json newest_session(const Scenario& s) {
    const CliResult r = s.cli({"sessions", "list", "--json"}, 60s);
    if (r.exit_code != 0) return {};
    auto j = nlohmann::json::parse(r.out, nullptr, false);
    if (j.is_discarded() || !j.is_array() || j.empty()) return {};
    return j.front();
}

TEST_F(KernelAppliance, DevicesFindsTheApplianceByVidPidThroughUsbhidAndStatusAnswers) {
    const CliResult devices = s().cli({"devices", "--json"}, 60s);
    ASSERT_EQ(devices.exit_code, 0) << devices.describe();
    auto list = nlohmann::json::parse(devices.out, nullptr, false);
    ASSERT_TRUE(list.is_array()) << devices.out;
    std::set<std::string> serials;
    for (const auto& d : list) serials.insert(d.value("serial", ""));
    EXPECT_EQ(serials.count(kernel_serial()), 1U) << devices.out;

    // `emask status` as a user runs it (a minute: under emulation the CLI
    // loads its libraries over 9p).
    const CliResult status = s().cli({"status", "--json"}, 60s);
    ASSERT_EQ(status.exit_code, 0) << status.describe();
    auto j = nlohmann::json::parse(status.out, nullptr, false);
    ASSERT_TRUE(j.is_object()) << status.out;
    EXPECT_EQ(j.value("state", ""), "idle") << status.out;
    EXPECT_EQ(j.value("board", ""), "sim-kernel") << status.out;
}

TEST_F(KernelAppliance, AFullScanSessionCrossesTheRealUsbStackAndIsPulledWhole) {
    const std::string out = fresh_dir("scan");
    const CliResult r = s().cli(
        {"scan", "--out", out, "--columns", "1024", "--speed", "72", "--timeout-s", "240", "--json"}, 300s);
    ASSERT_EQ(r.exit_code, 0) << r.describe() << "\n" << s().diagnostics();
    auto pulled = e2e::check_pulled_session(out);
    ASSERT_TRUE(pulled) << pulled.status().message();
    EXPECT_TRUE(pulled->problems.empty()) << pulled->describe();
    EXPECT_TRUE(pulled->complete()) << pulled->incomplete_reason();
    EXPECT_TRUE(pulled->has("panorama.png")) << out;
    // Every column of the turn came from a vivid frame placed at the drive's
    // angle over vcan0: none is left masked.
    const auto& pano = pulled->metadata.value("panorama", nlohmann::json::object());
    const auto& assembler = pano.value("assembler", nlohmann::json::object());
    const int columns = pulled->metadata.value("scan", nlohmann::json::object()).value("columns", 0);
    std::printf(
        "  scan: %d frames used, %d of %d columns filled, %d void, %.1f deg travelled, %d camera "
        "frames dropped\n",
        pano.value("frames_used", 0), assembler.value("columns_filled", 0), columns,
        assembler.value("columns_void", -1), assembler.value("travel_deg", 0.0),
        pano.value("camera_frames_dropped", -1));
    EXPECT_GT(pano.value("frames_used", 0), 100) << pano.dump();
    EXPECT_EQ(assembler.value("columns_filled", 0), columns) << pano.dump();
    EXPECT_EQ(assembler.value("columns_void", -1), 0) << pano.dump();
    EXPECT_GE(assembler.value("travel_deg", 0.0), 360.0) << pano.dump();
    EXPECT_EQ(pulled->metadata["camera"]["photo_camera"].value("url", ""), "v4l2:/dev/video0");
}

// Tracks for `seconds` through a DeviceClient over hidapi; `during` runs
// halfway (on this thread, while the device keeps streaming).
struct TrackRun {
    std::vector<ph::FrameHeader> frames;
    host::device::DeviceClientCounters counters;
    std::uint32_t session_id = 0;
};

void track_for(const Scenario& sc, std::chrono::seconds seconds, const std::function<void()>& during,
               TrackRun& run) {
    auto c = sc.host_client(60s);
    ASSERT_TRUE(c) << c.status().message();
    c->on_frame([&run](const host::device::FrameView& f) { run.frames.push_back(f.header); });
    ph::StartTracking t;
    // 15 Hz: under emulation the guest keeps up with it, so that the
    // camera's own drops (counted, never recorded) stay few.
    t.frame_rate_hz = 15;
    t.exposure_us = 2000;
    t.spot_size_q4_px = 6 * 16;
    t.seed_mode = ph::SeedMode::kAuto;
    t.max_spots = 16;
    host::device::CommandPolicy policy;
    policy.timeout = 5s;
    auto started = c->command_ok(t, policy);
    ASSERT_TRUE(started) << started.status().message() << "\n" << sc.diagnostics();
    c->pump(seconds / 2);
    if (during) during();
    c->pump(seconds / 2);
    auto stopped = c->command_ok(ph::Stop{}, policy);
    ASSERT_TRUE(stopped) << stopped.status().message() << "\n" << sc.diagnostics();
    c->pump(1s);  // the frames still in flight
    run.counters = c->counters();
}

std::uint32_t newest_tracking_id(const Scenario& sc) {
    const auto j = newest_session(sc);
    EXPECT_EQ(j.value("kind", ""), "track") << j.dump();
    return j.value("session_id", 0U);
}

TEST_F(KernelAppliance, ATrackingSessionStreamsCentroidFramesOverHidrawInSequence) {
    TrackRun run;
    ASSERT_NO_FATAL_FAILURE(track_for(s(), 8s, {}, run));
    ASSERT_GT(run.frames.size(), 60U) << "15 Hz for 8 s";
    EXPECT_EQ(run.counters.frames_incomplete, 0U);
    EXPECT_EQ(run.counters.undecodable, 0U);
    std::uint64_t gaps = 0;
    for (std::size_t i = 1; i < run.frames.size(); ++i) {
        ASSERT_GT(run.frames[i].frame_seq, run.frames[i - 1].frame_seq) << i;
        ASSERT_GT(run.frames[i].timestamp_us, run.frames[i - 1].timestamp_us) << i;
        gaps += run.frames[i].frame_seq != run.frames[i - 1].frame_seq + 1;
    }
    EXPECT_EQ(gaps, run.counters.frame_seq_gaps);
    std::printf("  tracking: %zu frames over hidraw, %llu gaps (%llu frames the device dropped)\n",
                run.frames.size(), static_cast<unsigned long long>(gaps),
                static_cast<unsigned long long>(run.counters.frames_skipped));

    const std::uint32_t id = newest_tracking_id(s());
    const std::string out = fresh_dir("tracking");
    const CliResult pull = s().cli({"sessions", "pull", std::to_string(id), "--out", out}, 120s);
    ASSERT_EQ(pull.exit_code, 0) << pull.describe();
    auto pulled = e2e::check_pulled_session(out);
    ASSERT_TRUE(pulled) << pulled.status().message();
    EXPECT_TRUE(pulled->problems.empty()) << pulled->describe();
    std::printf("  tracking: device session hid %s, tracker %s\n",
                pulled->metadata.value("hid", nlohmann::json::object()).dump().c_str(),
                pulled->metadata.value("tracker", nlohmann::json::object()).dump().c_str());
    auto device = e2e::read_device_tracks_csv(out + "/tracks.csv");
    ASSERT_TRUE(device) << device.status().message();
    std::size_t missing = 0;
    for (const auto& h : run.frames) missing += device->count(static_cast<std::int64_t>(h.frame_seq)) == 0;
    EXPECT_EQ(missing, 0U) << "frames the host got that the device's session lacks";
}

TEST_F(KernelAppliance, UnbindingTheUdcMidTrackingIsSurvivedCountedAndLosesNoRecordedFrame) {
    TrackRun run;
    bool unbound = false, rebound = false;
    ASSERT_NO_FATAL_FAILURE(track_for(
        s(), 10s,
        [&] {
            // The cable pulled: the host sees a disconnect, hidraw and
            // /dev/hidg0 go away; then plugged back in.
            unbound = run_shell(std::string("echo '' > ") + kGadgetUdc);
            std::this_thread::sleep_for(2s);
            rebound = run_shell(std::string("echo ") + kUdc + " > " + kGadgetUdc);
        },
        run));
    ASSERT_TRUE(unbound) << "could not unbind " << kGadgetUdc;
    ASSERT_TRUE(rebound) << "could not bind " << kUdc << " again";
    ASSERT_FALSE(run.frames.empty());
    // The host saw frames after the replug, and counted the ones it missed.
    EXPECT_GE(run.counters.frame_seq_gaps, 1U) << "2 s without USB and no gap counted";
    EXPECT_GT(run.counters.link_errors, 0U) << "the unplug was never noticed";
    std::uint64_t gaps = 0, skipped = 0;
    for (std::size_t i = 1; i < run.frames.size(); ++i) {
        const auto d = run.frames[i].frame_seq - run.frames[i - 1].frame_seq;
        ASSERT_GE(d, 1U) << i;
        gaps += d > 1;
        skipped += d - 1;
    }
    EXPECT_EQ(gaps, run.counters.frame_seq_gaps);
    EXPECT_EQ(skipped, run.counters.frames_skipped);

    // Nothing the device recorded is lost: its session is whole, holds every
    // frame the host got, and the frames it tracked while the host was away
    // (which the host never saw). A frame_seq in neither is one the camera
    // itself dropped, which the device counts (camera_frames_dropped).
    const std::uint32_t id = newest_tracking_id(s());
    const std::string out = fresh_dir("unplug");
    const CliResult pull = s().cli({"sessions", "pull", std::to_string(id), "--out", out}, 120s);
    ASSERT_EQ(pull.exit_code, 0) << pull.describe();
    auto pulled = e2e::check_pulled_session(out);
    ASSERT_TRUE(pulled) << pulled.status().message();
    EXPECT_TRUE(pulled->problems.empty()) << pulled->describe();
    EXPECT_TRUE(pulled->complete()) << pulled->incomplete_reason();
    const auto tracker = pulled->metadata.value("tracker", nlohmann::json::object());
    EXPECT_EQ(tracker.value("frames_not_recorded", -1), 0) << tracker.dump();
    auto device = e2e::read_device_tracks_csv(out + "/tracks.csv");
    ASSERT_TRUE(device) << device.status().message();
    std::set<std::uint32_t> host_seqs;
    for (const auto& h : run.frames) host_seqs.insert(h.frame_seq);
    std::size_t host_not_on_device = 0, device_only = 0;
    for (const std::uint32_t seq : host_seqs) host_not_on_device += device->count(seq) == 0;
    for (const auto& [seq, frame] : *device) {
        const auto u = static_cast<std::uint32_t>(seq);
        if (u > run.frames.front().frame_seq && u < run.frames.back().frame_seq && host_seqs.count(u) == 0)
            ++device_only;
    }
    std::printf(
        "  unplug: host %zu frames, %llu skipped in %llu gaps; device session %zu frames, %zu of them "
        "tracked while the host was away; camera drops %d\n",
        run.frames.size(), static_cast<unsigned long long>(run.counters.frames_skipped),
        static_cast<unsigned long long>(run.counters.frame_seq_gaps), device->size(), device_only,
        tracker.value("camera_frames_dropped", -1));
    EXPECT_EQ(host_not_on_device, 0U) << "frames the host got that the device's session lacks";
    EXPECT_GE(device_only, 10U)
        << "2 s unplugged at 15 Hz: the device should have recorded what the host missed";
}

TEST_F(KernelAppliance, Vcan0GoingDownMidScanLatchesTheDriveFaultKeepsTheDataAndClearsOnceItIsBack) {
    const std::string out = fresh_dir("can-fault");
    auto scan = s().spawn({"scan", "--out", out, "--columns", "1024", "--speed", "72", "--timeout-s", "240"});
    ASSERT_TRUE(scan) << scan.status().message();
    // Into the turn: the CLI's own progress line says the capture runs (a
    // status poll through a second CLI takes seconds under emulation, by
    // when a 10 s turn may be over).
    const auto capturing = [&] {
        const std::string err = scan->err_so_far();
        for (const char* p : {"scan: 10 %", "scan: 20 %", "scan: 30 %"})
            if (err.find(p) != std::string::npos) return true;
        return false;
    };
    const auto deadline = std::chrono::steady_clock::now() + 120s;
    while (!capturing() && scan->running() && std::chrono::steady_clock::now() < deadline)
        std::this_thread::sleep_for(100ms);
    ASSERT_TRUE(capturing()) << "the scan never reached 10 %: " << scan->err_so_far() << "\n"
                             << s().diagnostics();
    ASSERT_TRUE(run_shell("ip link set vcan0 down"));
    const CliResult r = scan->wait(180s);
    ASSERT_TRUE(run_shell("ip link set vcan0 up"));
    // The scan ended as incomplete (exit 4), with the data it had pulled.
    EXPECT_EQ(r.exit_code, 4) << r.describe() << "\n" << s().diagnostics();
    auto pulled = e2e::check_pulled_session(out);
    ASSERT_TRUE(pulled) << pulled.status().message();
    EXPECT_TRUE(pulled->problems.empty()) << pulled->describe();
    EXPECT_FALSE(pulled->complete());
    EXPECT_TRUE(pulled->has("panorama.png")) << "the partial panorama was not kept";
    std::printf("  can fault: incomplete because: %s\n", pulled->incomplete_reason().c_str());

    {
        auto c = s().host_client(60s);
        ASSERT_TRUE(c) << c.status().message();
        auto st = c->status();
        ASSERT_TRUE(st) << st.status().message();
        EXPECT_EQ(st->state, ph::DaemonState::kFault) << ph::to_string(st->state);
        EXPECT_NE(st->fault_bits, 0U);
    }
    // The bus is back: clearing the fault returns the appliance to Idle.
    const CliResult clear = s().cli({"clear-fault", "--all"}, 120s);
    EXPECT_EQ(clear.exit_code, 0) << clear.describe() << "\n" << s().diagnostics();
}

TEST_F(KernelAppliance, MalformedOutputReportsWrittenToTheDeviceAreAnsweredAndLeaveItIdle) {
    auto c = s().host_client(60s);
    ASSERT_TRUE(c) << c.status().message();
    const std::size_t n = c->endpoint().report_bytes();
    ASSERT_EQ(n, 1024U);
    std::vector<std::uint8_t> report(n, 0);
    report[0] = 0x10;
    report[1] = 0x42;
    report[2] = 0x42;
    report[3] = 0x7F;  // no such opcode
    auto unknown = c->send_raw(report, 0x4242, 10s);
    ASSERT_TRUE(unknown) << unknown.status().message();
    EXPECT_EQ(unknown->result, ph::ResultCode::kUnknownOpcode) << ph::to_string(unknown->result);
    EXPECT_EQ(static_cast<std::uint8_t>(unknown->opcode), 0x7F);

    // A start-scan whose columns are 0: well framed, malformed.
    std::fill(report.begin(), report.end(), 0);
    report[0] = 0x10;
    report[1] = 0x07;
    report[3] = static_cast<std::uint8_t>(ph::Opcode::kStartScan);
    auto bad = c->send_raw(report, 0x0007, 10s);
    ASSERT_TRUE(bad) << bad.status().message();
    EXPECT_TRUE(bad->result == ph::ResultCode::kMalformed || bad->result == ph::ResultCode::kBadArgument)
        << ph::to_string(bad->result);

    auto st = c->status();
    ASSERT_TRUE(st) << st.status().message();
    EXPECT_EQ(st->state, ph::DaemonState::kIdle);
}

}  // namespace
}  // namespace emask::kernel
