// The real hidsock backends of both sides (drivers/src/hid) through a running
// VirtualHidLink: bytes, boundaries, pacing, drops, unplug, restarts.
#include "emask/sim/virtual_hid.hpp"

#include <gtest/gtest.h>
#include <poll.h>
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "emask/drivers/clock.hpp"
#include "emask/drivers/hid_endpoint.hpp"
#include "emask/drivers/sim_socket.hpp"
#include "emask/protocol/hid/centroid_frame.hpp"
#include "emask/protocol/hid/frame_assembler.hpp"
#include "emask/protocol/sim/hid_wire.hpp"
#include "emask/sim/sim_listener.hpp"
#include "hid/hidsock_endpoint.hpp"

namespace emask::sim {
namespace {

namespace hid = emask::protocol::hid;
namespace ps = emask::protocol::sim;
using drivers::HidEndpoint;
using drivers::HidLinkState;
using drivers::HidSide;
using drivers::monotonic_now_us;
using drivers::StatusCode;
using Bytes = std::vector<std::uint8_t>;

bool mentions(const drivers::Status& s, const std::string& text) {
    return s.message().find(text) != std::string::npos;
}

Bytes make_report(std::uint8_t id, std::size_t n, std::uint32_t seed) {
    Bytes r(n);
    r[0] = id;
    for (std::size_t i = 1; i < n; ++i) r[i] = static_cast<std::uint8_t>((seed * 131U + i * 7U) & 0xFFU);
    return r;
}

class HidLinkTest : public ::testing::Test {
protected:
    void SetUp() override {
        char tmpl[] = "/tmp/emask-hid-XXXXXX";
        ASSERT_NE(::mkdtemp(tmpl), nullptr);
        dir_ = tmpl;
        path_ = dir_ + "/hid.sock";
    }
    void TearDown() override {
        link_.reset();
        std::error_code ec;
        std::filesystem::remove_all(dir_, ec);
    }

    void start(VirtualHidLinkOptions options = {}) {
        options.socket_path = path_;
        auto link = VirtualHidLink::start(world_, options);
        ASSERT_TRUE(link) << link.status().message();
        link_ = std::move(*link);
    }

    drivers::Expected<std::unique_ptr<HidEndpoint>> open(HidSide side, std::string suffix = "") {
        auto url = drivers::parse_hidsock_url("hidsock:" + path_ + suffix, "usb.hid");
        if (!url) return url.status();
        drivers::HidSockOptions options;
        options.reopen_interval_ms = 20;
        options.connect_timeout_ms = 1000;
        return drivers::open_hidsock_endpoint(*url, side, "usb.hid", options);
    }

    std::unique_ptr<HidEndpoint> must_open(HidSide side, std::string suffix = "") {
        auto ep = open(side, suffix);
        EXPECT_TRUE(ep) << ep.status().message();
        return ep ? std::move(*ep) : nullptr;
    }

    // The device end learns link changes from the records it reads.
    static bool wait_device_state(HidEndpoint& device, HidLinkState want, int limit_ms = 2000) {
        std::array<std::uint8_t, 1024> buf{};
        const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(limit_ms);
        while (std::chrono::steady_clock::now() < end) {
            (void)device.receive(buf, 5);
            if (device.state() == want) return true;
        }
        return device.state() == want;
    }

    // Both ends attached and the device told so.
    void connect_both(std::unique_ptr<HidEndpoint>& device, std::unique_ptr<HidEndpoint>& host,
                      std::string device_suffix = "") {
        device = must_open(HidSide::kDevice, device_suffix);
        ASSERT_TRUE(device);
        host = must_open(HidSide::kHost);
        ASSERT_TRUE(host);
        ASSERT_TRUE(wait_device_state(*device, HidLinkState::kUp));
    }

    World world_{42};
    std::string dir_;
    std::string path_;
    std::unique_ptr<VirtualHidLink> link_;
};

class HidLinkSizeTest : public HidLinkTest, public ::testing::WithParamInterface<std::size_t> {};

TEST_P(HidLinkSizeTest, CarriesTheExactBytesBothWays) {
    const std::size_t n = GetParam();
    start();
    std::unique_ptr<HidEndpoint> device, host;
    connect_both(device, host, ":" + std::to_string(n));
    EXPECT_EQ(host->report_bytes(), n);  // learnt from the link
    EXPECT_EQ(host->state(), HidLinkState::kUp);
    EXPECT_GE(host->fd(), 0);

    const Bytes in = make_report(0x02, n, 1);
    ASSERT_TRUE(device->send(in, 500));
    Bytes got(n + 16, 0xEE);  // larger than N: an over-long report would show
    auto r = host->receive(got, 1000);
    ASSERT_TRUE(r) << r.status().message();
    ASSERT_EQ(*r, n);
    EXPECT_EQ(Bytes(got.begin(), got.begin() + static_cast<std::ptrdiff_t>(n)), in);
    EXPECT_EQ(got[n], 0xEE);

    const Bytes out = make_report(0x10, n, 2);
    ASSERT_TRUE(host->send(out, 500));
    auto d = device->receive(got, 1000);
    ASSERT_TRUE(d) << d.status().message();
    EXPECT_EQ(Bytes(got.begin(), got.begin() + static_cast<std::ptrdiff_t>(n)), out);

    EXPECT_EQ(device->stats().reports_sent, 1U);
    EXPECT_EQ(device->stats().reports_received, 1U);
    EXPECT_EQ(host->stats().reports_sent, 1U);
    EXPECT_EQ(host->stats().reports_received, 1U);
    const auto s = link_->stats();
    EXPECT_EQ(s.in_reports_delivered, 1U);
    EXPECT_EQ(s.out_reports_delivered, 1U);
}

INSTANTIATE_TEST_SUITE_P(Sizes, HidLinkSizeTest, ::testing::Values(64U, 1024U));

TEST_F(HidLinkTest, KeepsReportBoundariesAndOrder) {
    start();
    std::unique_ptr<HidEndpoint> device, host;
    connect_both(device, host, ":64");
    constexpr int kReports = 30;
    for (int i = 0; i < kReports; ++i)
        ASSERT_TRUE(device->send(make_report(0x01, 64, static_cast<std::uint32_t>(i)), 500));
    Bytes got(200);
    for (int i = 0; i < kReports; ++i) {
        auto r = host->receive(got, 1000);
        ASSERT_TRUE(r) << i << ": " << r.status().message();
        ASSERT_EQ(*r, 64U);
        EXPECT_EQ(Bytes(got.begin(), got.begin() + 64), make_report(0x01, 64, static_cast<std::uint32_t>(i)))
            << i;
    }
    EXPECT_EQ(host->receive(got, 20).status().code(), StatusCode::kTimeout);  // nothing extra
}

// N reports take at least (N-1) intervals: one IN buffer, one poll per interval.
void expect_paced(HidEndpoint& device, HidEndpoint& host, std::size_t n_bytes, int reports,
                  std::uint32_t interval_us) {
    std::uint64_t last_rx_us = 0;
    int received = 0;
    std::thread reader([&] {
        Bytes got(n_bytes);
        for (int i = 0; i < reports; ++i) {
            auto r = host.receive(got, 2000);
            if (!r) return;
            ++received;
            last_rx_us = monotonic_now_us();
        }
    });
    const std::uint64_t t0 = monotonic_now_us();
    for (int i = 0; i < reports; ++i)
        ASSERT_TRUE(device.send(make_report(0x01, n_bytes, static_cast<std::uint32_t>(i)), 1000));
    reader.join();
    ASSERT_EQ(received, reports);
    const std::uint64_t elapsed_us = last_rx_us - t0;
    const std::uint64_t floor_us = static_cast<std::uint64_t>(reports - 1) * interval_us;
    EXPECT_GE(elapsed_us, floor_us);
    EXPECT_LE(elapsed_us, floor_us + 750'000U);  // a loaded 2-core machine
    std::printf("%d reports of %zu bytes at %u us: %.3f ms (floor %.3f ms)\n", reports, n_bytes, interval_us,
                static_cast<double>(elapsed_us) / 1000.0, static_cast<double>(floor_us) / 1000.0);
}

TEST_F(HidLinkTest, FullSpeedPacesOneReportPerMillisecond) {
    start();
    std::unique_ptr<HidEndpoint> device, host;
    connect_both(device, host, ":64");
    expect_paced(*device, *host, 64, 40, 1000);
    EXPECT_EQ(link_->stats().in_reports_dropped_host_full, 0U);
}

TEST_F(HidLinkTest, HighSpeedPacesOneReportPer125Microseconds) {
    start();
    std::unique_ptr<HidEndpoint> device, host;
    connect_both(device, host, ":1024");
    expect_paced(*device, *host, 1024, 60, 125);
}

TEST_F(HidLinkTest, HostNotReadingDropsNewReportsBeyondSixtyFour) {
    start();
    std::unique_ptr<HidEndpoint> device, host;
    connect_both(device, host, ":64");
    constexpr int kSent = 100;
    std::uint64_t worst_send_us = 0;
    for (int i = 0; i < kSent; ++i) {
        const std::uint64_t t = monotonic_now_us();
        ASSERT_TRUE(device->send(make_report(0x01, 64, static_cast<std::uint32_t>(i)), 200)) << i;
        worst_send_us = std::max(worst_send_us, monotonic_now_us() - t);
    }
    // The last report still needs its poll.
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    while (link_->stats().in_reports_delivered + link_->stats().in_reports_dropped_host_full < kSent &&
           std::chrono::steady_clock::now() < until)
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    const auto s = link_->stats();
    EXPECT_EQ(s.in_reports_delivered, 64U);
    EXPECT_EQ(s.in_reports_dropped_host_full, static_cast<std::uint64_t>(kSent - 64));
    EXPECT_EQ(s.host_queue_max_reports, 64U);
    EXPECT_LE(worst_send_us, 200'000U);  // the host polls even when nobody reads: never the timeout
    EXPECT_GE(worst_send_us, 1U);

    // hidraw keeps the oldest 64 and drops the new ones.
    Bytes got(64);
    for (int i = 0; i < 64; ++i) {
        auto r = host->receive(got, 500);
        ASSERT_TRUE(r) << i << ": " << r.status().message();
        EXPECT_EQ(got, make_report(0x01, 64, static_cast<std::uint32_t>(i))) << i;
    }
    EXPECT_EQ(host->receive(got, 20).status().code(), StatusCode::kTimeout);
    // Reading freed the queue: new reports arrive again.
    ASSERT_TRUE(device->send(make_report(0x01, 64, 999), 200));
    ASSERT_TRUE(host->receive(got, 500));
    EXPECT_EQ(got, make_report(0x01, 64, 999));
}

TEST_F(HidLinkTest, DeviceSendTimesOutWhileItsReportIsNotCollected) {
    VirtualHidLinkOptions options;
    options.interval_us = 1'000'000;  // the first poll comes 1 s after the link starts
    start(options);
    std::unique_ptr<HidEndpoint> device, host;
    connect_both(device, host, ":64");
    ASSERT_TRUE(device->send(make_report(0x01, 64, 1), 50));  // takes the one IN buffer
    const std::uint64_t t = monotonic_now_us();
    auto s = device->send(make_report(0x01, 64, 2), 50);
    const std::uint64_t took_us = monotonic_now_us() - t;
    EXPECT_EQ(s.code(), StatusCode::kTimeout) << s.message();
    EXPECT_TRUE(mentions(s, "has not collected the previous report within 50 ms")) << s.message();
    EXPECT_GE(took_us, 49'000U);
    EXPECT_LE(took_us, 500'000U);
    EXPECT_EQ(device->stats().reports_not_delivered, 1U);
    EXPECT_EQ(device->stats().reports_sent, 1U);
}

TEST_F(HidLinkTest, HostSendWaitsWhileTheDevicesFourOutRequestsAreUnread) {
    start();
    std::unique_ptr<HidEndpoint> device, host;
    connect_both(device, host, ":64");
    // 4 fill f_hid's OUT requests, the 5th waits in the host's OUT slot...
    for (int i = 0; i < 5; ++i)
        ASSERT_TRUE(host->send(make_report(0x10, 64, static_cast<std::uint32_t>(i)), 200)) << i;
    // ...so the 6th cannot go.
    const std::uint64_t t = monotonic_now_us();
    auto s = host->send(make_report(0x10, 64, 5), 40);
    const std::uint64_t took_us = monotonic_now_us() - t;
    EXPECT_EQ(s.code(), StatusCode::kTimeout) << s.message();
    EXPECT_GE(took_us, 39'000U);
    EXPECT_LE(took_us, 500'000U);
    EXPECT_GE(link_->stats().out_polls_nak, 1U);
    Bytes got(64);
    for (int i = 0; i < 5; ++i) {
        auto r = device->receive(got, 500);
        ASSERT_TRUE(r) << i << ": " << r.status().message();
        EXPECT_EQ(got, make_report(0x10, 64, static_cast<std::uint32_t>(i))) << i;
    }
    EXPECT_EQ(device->receive(got, 20).status().code(), StatusCode::kTimeout);
    EXPECT_EQ(link_->stats().out_reports_delivered, 5U);
}

TEST_F(HidLinkTest, RefusesReportsOfTheWrongLengthOrDirection) {
    start();
    std::unique_ptr<HidEndpoint> device, host;
    connect_both(device, host, ":64");
    auto s = device->send(make_report(0x01, 63, 0), 50);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
    EXPECT_TRUE(mentions(s, "63 bytes, expected exactly 64")) << s.message();
    EXPECT_EQ(device->send(make_report(0x01, 1024, 0), 50).code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(device->send(make_report(0x10, 64, 0), 50).code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(host->send(make_report(0x01, 64, 0), 50).code(), StatusCode::kInvalidArgument);
    Bytes small(63);
    EXPECT_EQ(host->receive(small, 0).status().code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(device->stats().reports_not_delivered, 0U);
    EXPECT_EQ(link_->stats().in_reports_sent, 0U);
}

TEST_F(HidLinkTest, HostUrlSizeMustMatchTheDevice) {
    start();
    auto device = must_open(HidSide::kDevice, ":1024");
    ASSERT_TRUE(device);
    auto host = open(HidSide::kHost, ":64");
    ASSERT_FALSE(host);
    EXPECT_EQ(host.status().code(), StatusCode::kProtocol);
    EXPECT_TRUE(mentions(host.status(), "uses 1024-byte reports, not 64")) << host.status().message();
}

TEST_F(HidLinkTest, NoHostIsLikeEshutdownAndNoDeviceIsNotFound) {
    start();
    auto host = open(HidSide::kHost);
    ASSERT_FALSE(host);
    EXPECT_EQ(host.status().code(), StatusCode::kNotFound);
    EXPECT_TRUE(mentions(host.status(), "no device end is connected")) << host.status().message();

    auto device = must_open(HidSide::kDevice, ":64");
    ASSERT_TRUE(device);
    EXPECT_EQ(device->state(), HidLinkState::kNoPeer);
    auto s = device->send(make_report(0x01, 64, 0), 50);
    EXPECT_EQ(s.code(), StatusCode::kDisconnected);
    EXPECT_TRUE(mentions(s, "no host end is attached")) << s.message();
    EXPECT_EQ(device->stats().reports_not_delivered, 1U);
    Bytes got(64);
    EXPECT_EQ(device->receive(got, 10).status().code(), StatusCode::kTimeout);  // like read() on hidg
    EXPECT_GE(link_->stats().host_refused_no_device, 1U);

    // The host program exits: the device has no host again.
    auto h = must_open(HidSide::kHost);
    ASSERT_TRUE(h);
    ASSERT_TRUE(wait_device_state(*device, HidLinkState::kUp));
    h.reset();
    ASSERT_TRUE(wait_device_state(*device, HidLinkState::kNoPeer));
    EXPECT_EQ(device->send(make_report(0x01, 64, 0), 50).code(), StatusCode::kDisconnected);
}

TEST_F(HidLinkTest, SecondDeviceOrHostIsRefusedNamingTheRole) {
    start();
    std::unique_ptr<HidEndpoint> device, host;
    connect_both(device, host, ":64");
    auto second = open(HidSide::kDevice, ":64");
    ASSERT_FALSE(second);
    EXPECT_EQ(second.status().code(), StatusCode::kProtocol);
    EXPECT_TRUE(mentions(second.status(), "a device end is already connected")) << second.status().message();
    auto second_host = open(HidSide::kHost);
    ASSERT_FALSE(second_host);
    EXPECT_TRUE(mentions(second_host.status(), "a host end is already connected"))
        << second_host.status().message();
    // The hub counts after it has sent the refusal: wait for it, bounded.
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(1);
    while (link_->stats().connections_refused < 2 && std::chrono::steady_clock::now() < until)
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    EXPECT_EQ(link_->stats().connections_refused, 2U);
    // The first pair still works.
    ASSERT_TRUE(device->send(make_report(0x01, 64, 3), 200));
    Bytes got(64);
    ASSERT_TRUE(host->receive(got, 500));
    EXPECT_EQ(got, make_report(0x01, 64, 3));
}

TEST_F(HidLinkTest, UnplugCutsBothEndsUntilReplug) {
    start();
    std::unique_ptr<HidEndpoint> device, host;
    connect_both(device, host, ":64");

    world_.faults.hid_unplugged = true;
    ++world_.faults.hid_plug_serial;
    ASSERT_TRUE(wait_device_state(*device, HidLinkState::kNoPeer));
    auto s = device->send(make_report(0x01, 64, 0), 50);
    EXPECT_EQ(s.code(), StatusCode::kDisconnected);
    EXPECT_TRUE(mentions(s, "unplugged")) << s.message();
    Bytes got(64);
    auto r = host->receive(got, 500);
    EXPECT_EQ(r.status().code(), StatusCode::kDisconnected);
    EXPECT_TRUE(mentions(r.status(), "the appliance is gone")) << r.status().message();
    EXPECT_EQ(host->state(), HidLinkState::kDown);
    EXPECT_EQ(host->fd(), -1);
    std::this_thread::sleep_for(std::chrono::milliseconds(30));                    // past the reopen interval
    EXPECT_EQ(host->receive(got, 10).status().code(), StatusCode::kDisconnected);  // still out
    EXPECT_EQ(link_->stats().unplugs, 1U);

    world_.faults.hid_unplugged = false;
    ++world_.faults.hid_plug_serial;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    while (host->state() != HidLinkState::kUp && std::chrono::steady_clock::now() < until) {
        (void)host->receive(got, 5);
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ASSERT_EQ(host->state(), HidLinkState::kUp);
    EXPECT_GE(host->stats().reopens, 1U);
    ASSERT_TRUE(wait_device_state(*device, HidLinkState::kUp));
    ASSERT_TRUE(device->send(make_report(0x01, 64, 7), 200));
    auto again = host->receive(got, 500);
    ASSERT_TRUE(again) << again.status().message();
    EXPECT_EQ(got, make_report(0x01, 64, 7));
    const auto st = link_->stats();
    EXPECT_EQ(st.replugs, 1U);
    EXPECT_EQ(st.host_connects, 2U);
}

TEST_F(HidLinkTest, BothEndsReconnectAfterTheSimulatorRestarts) {
    start();
    std::unique_ptr<HidEndpoint> device, host;
    connect_both(device, host, ":64");
    link_.reset();  // emask-sim stops
    Bytes got(64);
    EXPECT_EQ(host->receive(got, 200).status().code(), StatusCode::kDisconnected);
    ASSERT_TRUE(wait_device_state(*device, HidLinkState::kDown));
    auto s = device->send(make_report(0x01, 64, 0), 50);
    EXPECT_EQ(s.code(), StatusCode::kDisconnected);
    EXPECT_TRUE(mentions(s, "is gone (is emask-sim running?)")) << s.message();

    start();
    ASSERT_TRUE(wait_device_state(*device, HidLinkState::kNoPeer));
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    while (host->state() != HidLinkState::kUp && std::chrono::steady_clock::now() < until) {
        (void)host->receive(got, 5);
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ASSERT_EQ(host->state(), HidLinkState::kUp);
    ASSERT_TRUE(wait_device_state(*device, HidLinkState::kUp));
    ASSERT_TRUE(host->send(make_report(0x10, 64, 4), 200));
    ASSERT_TRUE(device->receive(got, 500));
    EXPECT_EQ(got, make_report(0x10, 64, 4));
}

TEST_F(HidLinkTest, PollInStaysSetForReportsReadPastBySend) {
    start();
    std::unique_ptr<HidEndpoint> device, host;
    connect_both(device, host, ":64");
    // An OUT report arrives while the device is busy sending: send() reads it
    // from the socket looking for kCollected; poll() must still say POLLIN.
    ASSERT_TRUE(host->send(make_report(0x10, 64, 1), 200));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // delivered to the device socket
    ASSERT_TRUE(device->send(make_report(0x01, 64, 1), 200));
    ASSERT_TRUE(
        device->send(make_report(0x01, 64, 2), 200));  // waits for kCollected, reads past the OUT report
    pollfd p{device->fd(), POLLIN, 0};
    ASSERT_EQ(::poll(&p, 1, 500), 1);
    Bytes got(64);
    auto r = device->receive(got, 0);
    ASSERT_TRUE(r) << r.status().message();
    EXPECT_EQ(got, make_report(0x10, 64, 1));
}

TEST_F(HidLinkTest, CentroidFramesSurviveTheLinkThroughFrameAssembler) {
    start();
    std::unique_ptr<HidEndpoint> device, host;
    connect_both(device, host, ":1024");
    hid::FrameHeader header{77, 123456789, 2000, 1920, 1080};
    std::vector<hid::SpotRecord> spots(150);
    for (std::size_t i = 0; i < spots.size(); ++i) {
        spots[i].id = static_cast<std::uint16_t>(i);
        spots[i].x_q10_px = static_cast<std::int32_t>(i * 1024 + 5);
        spots[i].y_q10_px = static_cast<std::int32_t>(i * 512 + 3);
        spots[i].intensity_dn = static_cast<std::uint32_t>(1000 + i);
    }
    const std::size_t parts = hid::reports_per_frame(spots.size(), hid::ReportSize::kHighSpeed);
    ASSERT_EQ(parts, 3U);
    Bytes report(1024);
    for (std::size_t i = 0; i < parts; ++i) {
        auto part = hid::make_frame_part(header, spots, i, hid::ReportSize::kHighSpeed);
        ASSERT_TRUE(part);
        ASSERT_TRUE(hid::encode(*part, report));
        ASSERT_TRUE(device->send(report, 500));
    }
    std::vector<hid::SpotRecord> storage(256);
    hid::FrameAssembler assembler(storage);
    hid::FrameAssembler::Outcome last = hid::FrameAssembler::Outcome::kDropped;
    for (std::size_t i = 0; i < parts; ++i) {
        ASSERT_TRUE(host->receive(report, 1000));
        auto part = hid::decode_centroid_frame(report);
        ASSERT_TRUE(part) << part.error().message();
        last = assembler.accept(*part);
    }
    ASSERT_EQ(last, hid::FrameAssembler::Outcome::kFrameComplete);
    EXPECT_EQ(assembler.header(), header);
    ASSERT_EQ(assembler.spots().size(), spots.size());
    EXPECT_TRUE(std::equal(spots.begin(), spots.end(), assembler.spots().begin()));
    EXPECT_EQ(assembler.frames_incomplete(), 0U);
}

TEST_F(HidLinkTest, MalformedRecordsAreCountedAndTheEndDropped) {
    start();
    auto device = must_open(HidSide::kDevice, ":64");
    ASSERT_TRUE(device);
    auto raw = drivers::connect_sim_socket(path_, ps::SimService::kHid, ps::SimRole::kHost, "raw host");
    ASSERT_TRUE(raw) << raw.status().message();
    std::array<std::uint8_t, 64> buf{};
    ASSERT_TRUE(drivers::receive_sim_record(raw->get(), buf, 1000));  // the link record
    const std::array<std::uint8_t, 3> junk{0x02, 0, 0};
    ASSERT_TRUE(drivers::send_sim_record(raw->get(), junk, 100));
    auto eof = drivers::receive_sim_record(raw->get(), buf, 1000);
    EXPECT_EQ(eof.status().code(), StatusCode::kDisconnected);
    EXPECT_EQ(link_->stats().protocol_errors, 1U);
}

TEST_F(HidLinkTest, HostCountsAReportOfTheWrongLengthAsMalformed) {
    // A hand-made hub that announces 64-byte reports and then sends 65.
    auto listener = SimListener::listen(path_, ps::SimService::kHid);
    ASSERT_TRUE(listener) << listener.status().message();
    std::thread hub([&] {
        auto peer = listener->accept(2000);
        if (!peer) return;
        std::array<std::uint8_t, ps::kHidRecordMaxBytes> rec{};
        auto n = ps::encode_hid_link(
            rec, 5, {ps::HidLinkStatus::kUp, true, {ps::HidSpeed::kFull, hid::ReportSize::kFullSpeed}, 1000});
        (void)drivers::send_sim_record(peer->fd.get(), std::span(rec.data(), *n), 100);
        std::array<std::uint8_t, 8 + 65> bad{0x02, 0, 0, 0, 5, 0, 0, 0, 0x01};
        (void)drivers::send_sim_record(peer->fd.get(), bad, 100);
        (void)drivers::receive_sim_record(peer->fd.get(), rec, 1000);  // until the client closes
    });
    auto host = must_open(HidSide::kHost);
    ASSERT_TRUE(host);
    Bytes got(128);
    auto r = host->receive(got, 1000);
    EXPECT_EQ(r.status().code(), StatusCode::kProtocol);
    EXPECT_TRUE(mentions(r.status(), "received a 65-byte report, expected 64")) << r.status().message();
    EXPECT_EQ(host->stats().reports_malformed, 1U);
    host.reset();
    hub.join();
}

}  // namespace
}  // namespace emask::sim

namespace emask::sim {
namespace {

TEST(HidSockUrl, ParsesPathAndOptionalSize) {
    auto u = drivers::parse_hidsock_url("hidsock:/run/emask-sim/hid.sock", "usb.hid");
    ASSERT_TRUE(u) << u.status().message();
    EXPECT_EQ(u->path, "/run/emask-sim/hid.sock");
    EXPECT_FALSE(u->report_size.has_value());
    auto s = drivers::parse_hidsock_url("hidsock:/x.sock:64", "usb.hid");
    ASSERT_TRUE(s);
    EXPECT_EQ(s->report_size, hid::ReportSize::kFullSpeed);

    auto bad = drivers::parse_hidsock_url("hidsock:/x.sock:100", "usb.hid");
    ASSERT_FALSE(bad);
    EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
    EXPECT_TRUE(mentions(bad.status(), "usb.hid = \"hidsock:/x.sock:100\": report size \"100\" must be 64"))
        << bad.status().message();
    EXPECT_FALSE(drivers::parse_hidsock_url("hidsock:/x.sock:64:1", "usb.hid"));
    EXPECT_FALSE(drivers::parse_hidsock_url("hidg:/dev/hidg0", "usb.hid"));
}

TEST(HidSockUrl, FactoryOpensBothSidesAndNamesAMissingSimulator) {
    auto device = drivers::open_hid_device_endpoint("hidsock:/nonexistent/emask-hid.sock", "usb.hid");
    ASSERT_FALSE(device);
    EXPECT_EQ(device.status().code(), StatusCode::kNotFound);
    EXPECT_TRUE(mentions(device.status(), "is emask-sim running?")) << device.status().message();
    auto host = drivers::open_hid_host_endpoint("hidsock:/nonexistent/emask-hid.sock", "host.hid");
    ASSERT_FALSE(host);
    EXPECT_EQ(host.status().code(), StatusCode::kNotFound);
    EXPECT_TRUE(mentions(host.status(), "host.hid")) << host.status().message();
}

}  // namespace
}  // namespace emask::sim
