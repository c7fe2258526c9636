// A CentroidFrame through the simulator's USB-HID link: the firmware's
// device endpoint (hidsock:PATH:1024) sends the parts of one frame encoded
// with the real protocol, the host CLI's endpoint (hidsock:PATH) receives
// them, and the host's FrameAssembler puts the same frame back together.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "emask/drivers/clock.hpp"
#include "emask/drivers/hid_endpoint.hpp"
#include "emask/protocol/hid/capacity.hpp"
#include "emask/protocol/hid/centroid_frame.hpp"
#include "emask/protocol/hid/frame_assembler.hpp"
#include "sim_process.hpp"

namespace emask::sim::testing {
namespace {

namespace ph = protocol::hid;

// Spots that use every field, including negative and sub-pixel coordinates.
std::vector<ph::SpotRecord> make_spots(std::size_t n, std::uint32_t salt) {
    std::vector<ph::SpotRecord> spots(n);
    for (std::size_t i = 0; i < n; ++i) {
        ph::SpotRecord& s = spots[i];
        s.id = static_cast<std::uint16_t>(i * 3 + salt);
        s.state = static_cast<ph::SpotState>(i % 4);
        s.merged = i % 5 == 0;
        s.near_edge = i % 7 == 0;
        s.rms_radius_q4_px = static_cast<std::uint8_t>(16 + i % 200);
        s.x_q10_px = static_cast<std::int32_t>(i * 4099 + salt) - 20'000;
        s.y_q10_px = static_cast<std::int32_t>(480 * 1024 - i * 3001 - salt);
        s.intensity_dn = static_cast<std::uint32_t>(100'000 + i * 977);
    }
    return spots;
}

TEST(WorldHil, CentroidFrameCrossesTheVirtualUsbIntact) {
    auto sim = SimProcess::start(std::vector<std::string>{});
    ASSERT_TRUE(sim) << sim.status().message();
    const std::string hid = sim->endpoint("hid");
    auto device = drivers::open_hid_device_endpoint("hidsock:" + hid + ":1024", "usb.hid");
    ASSERT_TRUE(device) << device.status().message();
    auto host = drivers::open_hid_host_endpoint("hidsock:" + hid, "--device");
    ASSERT_TRUE(host) << host.status().message();
    const ph::ReportSize size = ph::ReportSize::kHighSpeed;
    ASSERT_EQ((*host)->report_size(), size);

    std::array<ph::SpotRecord, 512> storage{};
    ph::FrameAssembler assembler(storage);
    std::vector<std::uint8_t> tx(ph::report_bytes(size));
    std::vector<std::uint8_t> rx(2048);

    // Three frames: 150 spots (3 parts of at most 71), 1 spot, 0 spots.
    const std::array<std::size_t, 3> counts{150, 1, 0};
    std::size_t reports = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (std::size_t k = 0; k < counts.size(); ++k) {
        ph::FrameHeader h;
        h.frame_seq = static_cast<std::uint32_t>(41 + k);
        h.timestamp_us = drivers::monotonic_now_us();
        h.exposure_us = 2000;
        h.width_px = 1456;
        h.height_px = 1088;
        const auto spots = make_spots(counts[k], static_cast<std::uint32_t>(k));
        const std::size_t parts = ph::reports_per_frame(spots.size(), size);
        ASSERT_EQ(parts, counts[k] == 150 ? 3U : 1U);
        for (std::size_t p = 0; p < parts; ++p) {
            auto part = ph::make_frame_part(h, spots, p, size);
            ASSERT_TRUE(part.ok());
            ASSERT_TRUE(ph::encode(*part, tx).ok());
            // The first send can race the link record saying the host is there.
            drivers::Status sent = (*device)->send(tx, 100);
            for (int tries = 0; !sent && sent.code() == drivers::StatusCode::kDisconnected && tries < 50;
                 ++tries) {
                std::this_thread::sleep_for(std::chrono::milliseconds(5));
                sent = (*device)->send(tx, 100);
            }
            ASSERT_TRUE(sent) << sent.message();
            auto got = (*host)->receive(rx, 500);
            ASSERT_TRUE(got) << got.status().message();
            ASSERT_EQ(*got, tx.size());
            // Exactly the bytes sent: the Report ID included, nothing added.
            ASSERT_TRUE(std::equal(tx.begin(), tx.end(), rx.begin())) << "part " << p << " of frame " << k;
            auto decoded = ph::decode_centroid_frame(std::span<const std::uint8_t>(rx.data(), *got));
            ASSERT_TRUE(decoded.ok());
            const auto outcome = assembler.accept(*decoded);
            ++reports;
            if (p + 1 < parts) {
                EXPECT_EQ(outcome, ph::FrameAssembler::Outcome::kPartStored);
            } else {
                ASSERT_EQ(outcome, ph::FrameAssembler::Outcome::kFrameComplete);
                EXPECT_EQ(assembler.header(), h);
                ASSERT_EQ(assembler.spots().size(), spots.size());
                EXPECT_TRUE(std::equal(spots.begin(), spots.end(), assembler.spots().begin()));
            }
        }
    }
    const double elapsed_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(assembler.frames_complete(), 3U);
    EXPECT_EQ(assembler.frames_incomplete(), 0U);
    EXPECT_EQ(assembler.parts_orphaned(), 0U);
    EXPECT_EQ((*device)->stats().reports_sent, reports);
    EXPECT_EQ((*host)->stats().reports_received, reports);
    EXPECT_EQ((*host)->stats().reports_malformed, 0U);
    // The device has one IN buffer and the host polls it every 125 us
    // (high speed), so N reports take at least (N - 1) intervals; a few ms
    // at most, even loaded.
    EXPECT_GE(elapsed_ms, static_cast<double>(reports - 1) * 0.125);
    EXPECT_LT(elapsed_ms, 1000.0);
    std::printf("%zu reports (3 frames, 151 spots) device -> host in %.2f ms\n", reports, elapsed_ms);
}

}  // namespace
}  // namespace emask::sim::testing
