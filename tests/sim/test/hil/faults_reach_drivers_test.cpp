// Faults reach the drivers, through a running emask-sim: each fault is set
// through the control socket while the firmware's unmodified driver is
// talking to the device, and the driver must report it the way it would
// report the real failure, within a bound.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "emask/drivers/camera.hpp"
#include "emask/drivers/can_bus.hpp"
#include "emask/drivers/clock.hpp"
#include "emask/drivers/hid_endpoint.hpp"
#include "emask/drivers/light_controller.hpp"
#include "emask/drivers/modbus_link.hpp"
#include "emask/drivers/turntable.hpp"
#include "emask/protocol/hid/centroid_frame.hpp"
#include "sim_process.hpp"

namespace emask::sim::testing {
namespace {

using drivers::MonotonicUs;
using drivers::StatusCode;
using drivers::TurntableActivity;
using drivers::TurntableFault;
using drivers::TurntablePhase;
using drivers::TurntableStatus;
namespace ph = protocol::hid;

double ms(MonotonicUs from, MonotonicUs to) {
    return (static_cast<double>(to) - static_cast<double>(from)) / 1000.0;
}

// A turntable master on the sim's bus, brought up and enabled.
struct Table {
    std::unique_ptr<drivers::CanBus> bus;
    std::unique_ptr<drivers::Turntable> tt;
};

void bring_up(const SimProcess& sim, Table& t) {
    auto bus = drivers::open_can_bus("simcan:" + sim.endpoint("can"), "can.bus");
    ASSERT_TRUE(bus) << bus.status().message();
    t.bus = std::move(*bus);
    auto tt = drivers::Turntable::create(*t.bus, drivers::TurntableConfig{});
    ASSERT_TRUE(tt) << tt.status().message();
    t.tt = std::move(*tt);
    ASSERT_TRUE(t.tt->start());
    auto up = t.tt->run_until([](const TurntableStatus& s) { return s.phase == TurntablePhase::kRunning; },
                              5'000'000, "bring-up");
    ASSERT_TRUE(up) << up.message();
    ASSERT_TRUE(t.tt->enable());
    auto en = t.tt->run_until(
        [](const TurntableStatus& s) { return s.enabled && s.activity == TurntableActivity::kIdle; },
        3'000'000, "enable");
    ASSERT_TRUE(en) << en.message();
}

// Polls the master until it reports a fault, at most `limit_us`.
bool poll_until_faulted(drivers::Turntable& tt, MonotonicUs limit_us) {
    const MonotonicUs end = drivers::monotonic_now_us() + limit_us;
    while (drivers::monotonic_now_us() < end) {
        (void)tt.poll(2'000);
        if (tt.status().faulted()) return true;
    }
    return false;
}

TEST(WorldHilFaults, DriveFaultReachesTheMasterAsItsEmcy) {
    auto sim = SimProcess::start(std::vector<std::string>{});
    ASSERT_TRUE(sim) << sim.status().message();
    Table t;
    ASSERT_NO_FATAL_FAILURE(bring_up(*sim, t));
    ASSERT_TRUE(t.tt->spin(20.0));
    const MonotonicUs spin_until = drivers::monotonic_now_us() + 300'000;
    while (drivers::monotonic_now_us() < spin_until) (void)t.tt->poll(2'000);
    ASSERT_FALSE(t.tt->status().faulted()) << t.tt->status().fault_text();

    const MonotonicUs t0 = drivers::monotonic_now_us();
    ASSERT_TRUE(sim->ctl("fault drive.fault 0x7500"));
    ASSERT_TRUE(poll_until_faulted(*t.tt, 1'000'000)) << "no fault within 1 s";
    const TurntableStatus& s = t.tt->status();
    EXPECT_EQ(s.fault, TurntableFault::kEmergency) << s.fault_text();
    EXPECT_EQ(s.emcy_code, 0x7500);
    EXPECT_GE(s.emcy_received, 1U);
    // The drive reacts at its next tick; the EMCY crosses the hub at once.
    EXPECT_GE(s.fault_us, t0);
    EXPECT_LT(ms(t0, s.fault_us), 200.0);
    std::printf("drive.fault 0x7500 -> master fault %s (EMCY 0x%04x) %.2f ms after the ctl command\n",
                drivers::to_string(s.fault), s.emcy_code, ms(t0, s.fault_us));
}

TEST(WorldHilFaults, DriveHeartbeatStopIsSeenAfterTheConsumerTimeout) {
    auto sim = SimProcess::start(std::vector<std::string>{});
    ASSERT_TRUE(sim) << sim.status().message();
    Table t;
    ASSERT_NO_FATAL_FAILURE(bring_up(*sim, t));
    const MonotonicUs settle_until = drivers::monotonic_now_us() + 300'000;
    while (drivers::monotonic_now_us() < settle_until) (void)t.tt->poll(2'000);
    ASSERT_FALSE(t.tt->status().faulted()) << t.tt->status().fault_text();

    const MonotonicUs t0 = drivers::monotonic_now_us();
    ASSERT_TRUE(sim->ctl("fault drive.heartbeat_stop"));
    ASSERT_TRUE(poll_until_faulted(*t.tt, 1'500'000)) << "no fault within 1.5 s";
    const TurntableStatus& s = t.tt->status();
    EXPECT_EQ(s.fault, TurntableFault::kHeartbeatLost) << s.fault_text();
    // The last heartbeat came at most one producer period (100 ms) before
    // the fault was set; the consumer times out 300 ms after it.
    const double after_ms = ms(t0, s.fault_us);
    EXPECT_GE(after_ms, 300.0 - 100.0 - 10.0);
    EXPECT_LT(after_ms, 300.0 + 100.0);
    std::printf("drive.heartbeat_stop -> %s %.1f ms after the ctl command (timeout 300 ms, period 100 ms)\n",
                drivers::to_string(s.fault), after_ms);
}

TEST(WorldHilFaults, ModbusTimeoutMakesTheLightControllerTimeOut) {
    auto sim = SimProcess::start(std::vector<std::string>{});
    ASSERT_TRUE(sim) << sim.status().message();
    auto link =
        drivers::open_modbus_link("rtu:" + sim->endpoint("modbus_rtu_link") + ":115200:8N1:1", "modbus.link");
    ASSERT_TRUE(link) << link.status().message();
    drivers::LightControllerOptions o;
    o.timeout_ms = 100;
    o.attempts = 1;  // one request per call, so the time is one timeout
    o.manage_watchdog = false;
    auto lc = drivers::LightController::start(std::move(*link), o);
    ASSERT_TRUE(lc) << lc.status().message();
    ASSERT_TRUE((*lc)->status());

    ASSERT_TRUE(sim->ctl("fault modbus.timeout on"));
    const MonotonicUs t0 = drivers::monotonic_now_us();
    auto st = (*lc)->status();
    const MonotonicUs t1 = drivers::monotonic_now_us();
    ASSERT_FALSE(st) << "the controller answered with modbus.timeout on";
    EXPECT_EQ(st.status().code(), StatusCode::kTimeout) << st.status().message();
    EXPECT_GE(ms(t0, t1), 100.0);  // it waited its whole timeout
    EXPECT_LT(ms(t0, t1), 400.0);
    EXPECT_GE((*lc)->counters().timeouts, 1U);
    auto set = (*lc)->set_intensity(drivers::LightChannel::kCoax, 500);
    ASSERT_FALSE(set);
    EXPECT_EQ(set.code(), StatusCode::kTimeout) << set.message();

    // Off again: the link waits out the late-reply window, then it works.
    ASSERT_TRUE(sim->ctl("fault modbus.timeout off"));
    auto back = (*lc)->status();
    EXPECT_TRUE(back) << back.status().message();
    std::printf("modbus.timeout on -> kTimeout after %.1f ms (timeout 100 ms)\n", ms(t0, t1));
}

TEST(WorldHilFaults, CameraDropShowsAsSequenceGaps) {
    auto sim = SimProcess::start(std::vector<std::string>{"--scene", "scan"});
    ASSERT_TRUE(sim) << sim.status().message();
    auto url = drivers::parse_device_url("simcam:" + sim->endpoint("camera"), "camera.device");
    ASSERT_TRUE(url) << url.status().message();
    auto cam = drivers::open_camera(*url, "camera.device");
    ASSERT_TRUE(cam) << cam.status().message();
    drivers::CameraConfig cfg;
    cfg.width_px = 320;
    cfg.height_px = 240;
    cfg.frame_duration_us = 20'000;
    cfg.exposure_us = 2'000;
    ASSERT_TRUE((*cam)->validate(cfg));
    ASSERT_TRUE((*cam)->configure(cfg));
    ASSERT_TRUE(sim->ctl("fault camera.drop 50"));
    ASSERT_TRUE((*cam)->start());

    std::vector<std::uint64_t> seqs;
    std::uint64_t dropped = 0, gaps = 0;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(4);
    while (seqs.size() < 20 && std::chrono::steady_clock::now() < deadline) {
        auto f = (*cam)->next_frame(std::chrono::milliseconds(200));
        if (!f) {
            ASSERT_EQ(f.status().code(), StatusCode::kTimeout) << f.status().message();
            continue;
        }
        const std::uint64_t expected_gap =
            seqs.empty() ? f->meta().sequence : f->meta().sequence - seqs.back() - 1;
        EXPECT_EQ(f->meta().dropped_before, expected_gap) << "frame " << f->meta().sequence;
        dropped += f->meta().dropped_before;
        if (f->meta().dropped_before > 0) ++gaps;
        seqs.push_back(f->meta().sequence);
    }
    ASSERT_EQ(seqs.size(), 20U);
    ASSERT_TRUE((*cam)->stop());
    EXPECT_GT(gaps, 0U);
    EXPECT_EQ((*cam)->stats().frames_dropped, dropped);

    // The truth says why each missing number is missing.
    std::map<std::uint64_t, std::string> fate;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    while (!fate.count(seqs.back()) && std::chrono::steady_clock::now() < until) {
        fate.clear();
        std::ifstream in(sim->endpoint("camera_truth"));
        std::string line;
        while (std::getline(in, line)) {
            auto j = nlohmann::json::parse(line, nullptr, false);
            if (j.is_discarded()) continue;
            fate[j["seq"].get<std::uint64_t>()] = j["fate"].get<std::string>();
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    std::uint64_t drop_fault = 0;
    for (std::uint64_t s = 0; s <= seqs.back(); ++s) {
        ASSERT_TRUE(fate.count(s)) << "no truth line for slot " << s;
        const bool got = std::find(seqs.begin(), seqs.end(), s) != seqs.end();
        if (got) {
            EXPECT_EQ(fate[s], "delivered") << "slot " << s;
        } else {
            EXPECT_NE(fate[s], "delivered") << "slot " << s << " was delivered but never reached us";
        }
        if (fate[s] == "drop-fault") ++drop_fault;
    }
    // 50 % of the slots, give or take what 20 + ~20 draws allow.
    const double share = static_cast<double>(drop_fault) / static_cast<double>(seqs.back() + 1);
    EXPECT_GT(share, 0.2);
    EXPECT_LT(share, 0.8);
    std::printf("camera.drop 50 -> %llu frames dropped in %llu gaps over %llu slots (%.0f %% drop-fault)\n",
                static_cast<unsigned long long>(dropped), static_cast<unsigned long long>(gaps),
                static_cast<unsigned long long>(seqs.back() + 1), share * 100.0);
}

// One whole CentroidFrame report with a few spots.
std::vector<std::uint8_t> centroid_report(std::uint32_t frame_seq, ph::ReportSize size) {
    ph::FrameHeader h;
    h.frame_seq = frame_seq;
    h.timestamp_us = 1'000'000U + frame_seq;
    h.exposure_us = 2000;
    h.width_px = 640;
    h.height_px = 480;
    std::vector<ph::SpotRecord> spots(3);
    for (std::size_t i = 0; i < spots.size(); ++i) {
        spots[i].id = static_cast<std::uint16_t>(i);
        spots[i].x_q10_px = static_cast<std::int32_t>((100 + i) * 1024);
        spots[i].y_q10_px = static_cast<std::int32_t>((200 + frame_seq) * 1024);
        spots[i].intensity_dn = 1000;
    }
    auto part = ph::make_frame_part(h, spots, 0, size);
    EXPECT_TRUE(part.ok());
    std::vector<std::uint8_t> report(ph::report_bytes(size));
    if (part) {
        EXPECT_TRUE(ph::encode(*part, report).ok());
    }
    return report;
}

// Sends from `device` until the host end takes it: the first send after a
// (re)connect can race the link record that says the host is there.
drivers::Status send_when_up(drivers::HidEndpoint& device, std::span<const std::uint8_t> report,
                             int limit_ms) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(limit_ms);
    drivers::Status s = device.send(report, 50);
    while (!s && std::chrono::steady_clock::now() < end) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
        s = device.send(report, 50);
    }
    return s;
}

TEST(WorldHilFaults, HidUnplugAndReplugReachBothEnds) {
    auto sim = SimProcess::start(std::vector<std::string>{});
    ASSERT_TRUE(sim) << sim.status().message();
    const std::string hid = sim->endpoint("hid");
    auto device = drivers::open_hid_device_endpoint("hidsock:" + hid + ":1024", "usb.hid");
    ASSERT_TRUE(device) << device.status().message();
    auto host = drivers::open_hid_host_endpoint("hidsock:" + hid, "--device");
    ASSERT_TRUE(host) << host.status().message();
    EXPECT_EQ((*host)->report_size(), ph::ReportSize::kHighSpeed);  // learnt from the link

    std::vector<std::uint8_t> rx(2048);
    const auto r1 = centroid_report(1, ph::ReportSize::kHighSpeed);
    ASSERT_TRUE(send_when_up(**device, r1, 1000));
    auto got = (*host)->receive(rx, 500);
    ASSERT_TRUE(got) << got.status().message();
    ASSERT_EQ(*got, r1.size());
    EXPECT_TRUE(std::equal(r1.begin(), r1.end(), rx.begin()));

    // Unplug: the device's next send fails at once with kDisconnected, the
    // host's reader sees the appliance gone.
    const MonotonicUs t0 = drivers::monotonic_now_us();
    ASSERT_TRUE(sim->ctl("fault hid.unplug"));
    drivers::Status dev_send = drivers::Status::ok();
    MonotonicUs t_dev = 0;
    while (drivers::monotonic_now_us() < t0 + 1'000'000) {
        dev_send = (*device)->send(centroid_report(2, ph::ReportSize::kHighSpeed), 50);
        if (!dev_send && dev_send.code() == StatusCode::kDisconnected) {
            t_dev = drivers::monotonic_now_us();
            break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    ASSERT_NE(t_dev, 0U) << "the device end never saw the unplug: " << dev_send.message();
    EXPECT_NE(dev_send.message().find("unplugged"), std::string::npos) << dev_send.message();
    EXPECT_EQ((*device)->state(), drivers::HidLinkState::kNoPeer);  // open, nobody on the other end
    EXPECT_LT(ms(t0, t_dev), 100.0);                                // the hub looks at the fault every 2 ms

    auto host_rx = (*host)->receive(rx, 500);
    ASSERT_FALSE(host_rx) << "the host still received after the unplug";
    EXPECT_EQ(host_rx.status().code(), StatusCode::kDisconnected) << host_rx.status().message();
    EXPECT_EQ((*host)->state(), drivers::HidLinkState::kDown);
    const auto reopens_before = (*host)->stats().reopens;

    // Replug: the host end reopens by itself (at most every 500 ms) when it
    // is used, and reports flow again.
    const MonotonicUs t1 = drivers::monotonic_now_us();
    ASSERT_TRUE(sim->ctl("fault hid.replug"));
    MonotonicUs t_up = 0;
    while (drivers::monotonic_now_us() < t1 + 2'000'000) {
        auto r = (*host)->receive(rx, 20);
        if ((*host)->state() == drivers::HidLinkState::kUp) {
            t_up = drivers::monotonic_now_us();
            break;
        }
        (void)r;
    }
    ASSERT_NE(t_up, 0U) << "the host end did not reconnect within 2 s";
    EXPECT_LT(ms(t1, t_up), 1000.0);  // one reopen interval plus a loaded box
    EXPECT_GT((*host)->stats().reopens, reopens_before);
    const auto r3 = centroid_report(3, ph::ReportSize::kHighSpeed);
    ASSERT_TRUE(send_when_up(**device, r3, 1000));
    auto again = (*host)->receive(rx, 500);
    ASSERT_TRUE(again) << again.status().message();
    ASSERT_EQ(*again, r3.size());
    EXPECT_TRUE(std::equal(r3.begin(), r3.end(), rx.begin()));
    std::printf(
        "hid.unplug -> device kDisconnected after %.2f ms; hid.replug -> host up again after %.1f ms\n",
        ms(t0, t_dev), ms(t1, t_up));
}

}  // namespace
}  // namespace emask::sim::testing
