// Tier 3, one real backend at a time against its real kernel driver, inside
// the QEMU guest (docs/testing.md): the firmware's and the host's own driver
// code, opened by the same URLs the boards use, with nothing in between.
//   - SocketCAN on vcan0: frames cross between two raw sockets in order,
//     with kernel timestamps on CLOCK_MONOTONIC; a downed interface is
//     reported as such, and the bus works again when it is back up;
//   - V4L2 on vivid: the board's size, format and frame rate are negotiated,
//     frames come in sequence with monotonic end-of-frame timestamps;
//   - USB-HID: the gadget's /dev/hidg0 (hidg:) and the host's hidraw node
//     found by VID:PID through usbhid (hidapi:) exchange reports both ways,
//     which proves the kernel took the protocol's report descriptor.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <numeric>
#include <thread>
#include <vector>

#include "emask/drivers/camera.hpp"
#include "emask/drivers/can_bus.hpp"
#include "emask/drivers/clock.hpp"
#include "emask/drivers/device_url.hpp"
#include "emask/drivers/hid_endpoint.hpp"
#include "emask/drivers/hidapi_endpoint.hpp"
#include "emask/protocol/hid/hid.hpp"
#include "kernel_guest.hpp"

namespace emask::kernel {
namespace {

using namespace std::chrono_literals;
using drivers::monotonic_now_us;
using drivers::MonotonicUs;
using drivers::StatusCode;
namespace ph = protocol::hid;

drivers::CanFrame numbered_frame(std::uint32_t id, std::uint32_t n) {
    drivers::CanFrame f{};
    f.can_id = id;
    f.len = 4;
    f.data[0] = static_cast<std::uint8_t>(n);
    f.data[1] = static_cast<std::uint8_t>(n >> 8);
    f.data[2] = static_cast<std::uint8_t>(n >> 16);
    f.data[3] = static_cast<std::uint8_t>(n >> 24);
    return f;
}

TEST(KernelSocketCan, FramesCrossVcanInOrderWithMonotonicKernelTimestamps) {
    auto a = drivers::open_can_bus("socketcan:vcan0", "test.a");
    ASSERT_TRUE(a) << a.status().message();
    auto b = drivers::open_can_bus("socketcan:vcan0", "test.b");
    ASSERT_TRUE(b) << b.status().message();
    const std::uint32_t ids[] = {0x321};
    ASSERT_TRUE((*b)->set_filters(ids));

    constexpr std::uint32_t kFrames = 200;
    const MonotonicUs before = monotonic_now_us();
    for (std::uint32_t n = 0; n < kFrames; ++n) {
        ASSERT_TRUE((*a)->send(numbered_frame(0x321, n))) << n;
        if (n % 20 == 0) {
            ASSERT_TRUE((*a)->send(numbered_frame(0x322, n)));  // filtered out at b
        }
    }
    MonotonicUs last = 0;
    for (std::uint32_t n = 0; n < kFrames; ++n) {
        auto rx = (*b)->receive(5'000'000);
        ASSERT_TRUE(rx) << "frame " << n << ": " << rx.status().message();
        ASSERT_FALSE(rx->is_error());
        EXPECT_EQ(rx->frame.can_id, 0x321U);
        const std::uint32_t got = rx->frame.data[0] | (rx->frame.data[1] << 8) | (rx->frame.data[2] << 16) |
                                  (static_cast<std::uint32_t>(rx->frame.data[3]) << 24);
        ASSERT_EQ(got, n) << "out of order or lost";
        // The kernel's stamp, moved to CLOCK_MONOTONIC: between the first send and now.
        EXPECT_GE(rx->timestamp_us, before);
        EXPECT_LE(rx->timestamp_us, monotonic_now_us());
        EXPECT_GE(rx->timestamp_us, last);
        last = rx->timestamp_us;
    }
    auto none = (*b)->receive(200'000);
    EXPECT_FALSE(none) << "a frame the filter should have stopped: id 0x" << std::hex << none->frame.can_id;
    EXPECT_EQ((*b)->stats().rx_dropped, 0U);
}

TEST(KernelSocketCan, ADownedInterfaceIsReportedAndTheBusWorksAgainWhenItIsUp) {
    auto a = drivers::open_can_bus("socketcan:vcan0", "test.a");
    ASSERT_TRUE(a) << a.status().message();
    ASSERT_TRUE(run_shell("ip link set vcan0 down")) << "ip link set vcan0 down";
    const auto sent = (*a)->send(numbered_frame(0x123, 1));
    const auto reopened = drivers::open_can_bus("socketcan:vcan0", "can.bus");
    ASSERT_TRUE(run_shell("ip link set vcan0 up")) << "ip link set vcan0 up";

    ASSERT_FALSE(sent) << "a send on a downed interface succeeded";
    EXPECT_EQ(sent.code(), StatusCode::kDisconnected) << sent.message();
    EXPECT_NE(sent.message().find("vcan0"), std::string::npos) << sent.message();
    ASSERT_FALSE(reopened) << "opening a downed interface succeeded";
    EXPECT_EQ(reopened.status().code(), StatusCode::kDisconnected) << reopened.status().message();
    EXPECT_NE(reopened.status().message().find("is down"), std::string::npos) << reopened.status().message();

    auto b = drivers::open_can_bus("socketcan:vcan0", "test.b");
    ASSERT_TRUE(b) << b.status().message();
    ASSERT_TRUE((*a)->send(numbered_frame(0x123, 2))) << "the bus did not come back";
    auto rx = (*b)->receive(5'000'000);
    ASSERT_TRUE(rx) << rx.status().message();
    EXPECT_EQ(rx->frame.data[0], 2);

    auto missing = drivers::open_can_bus("socketcan:vcan9", "can.bus");
    ASSERT_FALSE(missing);
    EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
    EXPECT_NE(missing.status().message().find("vcan9"), std::string::npos) << missing.status().message();
}

TEST(KernelV4l2, VividNegotiatesTheBoardModeAndStampsFramesInOrderOnTheMonotonicClock) {
    const Board board = kernel_board();
    auto url = drivers::parse_device_url(board.camera_url, "camera.device");
    ASSERT_TRUE(url) << url.status().message();
    auto cam = drivers::open_camera(*url, "camera.device");
    ASSERT_TRUE(cam) << cam.status().message();

    drivers::CameraConfig want;
    want.width_px = board.width_px;
    want.height_px = board.height_px;
    want.format = drivers::PixelFormat::kMono8;
    want.frame_duration_us = board.frame_duration_us;
    want.buffer_count = 4;
    drivers::CameraConfig config = want;
    auto checked = (*cam)->validate(config);
    ASSERT_TRUE(checked) << checked.status().message();
    for (const auto& note : checked->notes) std::printf("  vivid: %s\n", note.c_str());
    // The board's mode is one vivid offers: nothing about it was adjusted.
    EXPECT_EQ(config.width_px, want.width_px);
    EXPECT_EQ(config.height_px, want.height_px);
    EXPECT_EQ(config.format, want.format);
    EXPECT_EQ(config.frame_duration_us, want.frame_duration_us);
    ASSERT_TRUE((*cam)->configure(config));
    // What vivid does after S_FMT and S_PARM, read back: the board's rate,
    // not the next faster one of its list.
    EXPECT_EQ((*cam)->active_config().frame_duration_us, want.frame_duration_us);
    const auto& format = (*cam)->stream_format();
    EXPECT_EQ(format.width_px, want.width_px);
    EXPECT_EQ(format.height_px, want.height_px);
    EXPECT_GE(format.planes[0].stride_bytes, want.width_px);
    EXPECT_GE(format.buffer_count, 2U);

    ASSERT_TRUE((*cam)->start());
    constexpr int kFrames = 45;
    std::vector<drivers::FrameMeta> metas;
    std::uint64_t lit_pixels = 0;
    for (int i = 0; i < kFrames; ++i) {
        auto frame = (*cam)->next_frame(5000ms);
        ASSERT_TRUE(frame) << "frame " << i << ": " << frame.status().message();
        const MonotonicUs now = monotonic_now_us();
        metas.push_back(frame->meta());
        // vivid stamps each buffer with its ideal time on its own schedule
        // (stream start + sequence x period), which a frame may reach a
        // little before the kthread delivers it: at most one period ahead.
        EXPECT_LE(frame->meta().device_time_us, now + want.frame_duration_us)
            << "a timestamp in the future: not CLOCK_MONOTONIC?";
        EXPECT_GT(frame->meta().device_time_us + 2'000'000, now)
            << "a timestamp seconds old: not CLOCK_MONOTONIC?";
        auto luma = frame->view().luma8();
        ASSERT_TRUE(luma.has_value());
        ASSERT_EQ(luma->width_px, want.width_px);
        for (std::uint32_t x = 0; x < luma->width_px; x += 7)
            lit_pixels += luma->at(x, luma->height_px / 2) > 16;
    }
    ASSERT_TRUE((*cam)->stop());
    EXPECT_GT(lit_pixels, 0U) << "every frame black: no test pattern drawn";

    EXPECT_EQ(metas.front().timestamp_source, drivers::TimestampSource::kEndOfFrame);
    std::uint64_t lost = 0;
    std::vector<double> intervals;
    for (std::size_t i = 1; i < metas.size(); ++i) {
        ASSERT_GT(metas[i].sequence, metas[i - 1].sequence) << "sequence went backwards at " << i;
        ASSERT_GT(metas[i].device_time_us, metas[i - 1].device_time_us) << "time went backwards at " << i;
        lost += metas[i].sequence - metas[i - 1].sequence - 1;
        EXPECT_EQ(metas[i].dropped_before, metas[i].sequence - metas[i - 1].sequence - 1) << i;
        intervals.push_back(static_cast<double>(metas[i].device_time_us - metas[i - 1].device_time_us) /
                            static_cast<double>(metas[i].sequence - metas[i - 1].sequence));
    }
    std::sort(intervals.begin(), intervals.end());
    const double median_us = intervals[intervals.size() / 2];
    std::printf("  vivid: %d frames, median %.0f us a frame (board %u us), %llu lost in the guest\n", kFrames,
                median_us, want.frame_duration_us, static_cast<unsigned long long>(lost));
    // vivid paces by the requested interval on its own clock: within 15 %
    // even under emulation (a slow guest loses frames, it does not slow the
    // clock).
    EXPECT_GT(median_us, 0.85 * want.frame_duration_us);
    EXPECT_LT(median_us, 1.15 * want.frame_duration_us);
}

TEST(KernelHid, GadgetAndHidrawExchangeReportsBothWaysAndTheHostFindsItByVidPid) {
    auto found = drivers::enumerate_hid_devices(protocol::hid::kUsbVendorId, protocol::hid::kUsbProductId);
    ASSERT_TRUE(found) << found.status().message();
    ASSERT_EQ(found->size(), 1U) << "one emask appliance on the dummy USB bus";
    const drivers::HidDeviceInfo& info = found->front();
    EXPECT_EQ(info.serial, kernel_serial());
    EXPECT_EQ(info.manufacturer, "emask");
    EXPECT_TRUE(drivers::is_hidraw_path(info.path)) << info.path;

    auto device = drivers::open_hid_device_endpoint("hidg:/dev/hidg0:1024", "usb.hid");
    ASSERT_TRUE(device) << device.status().message();
    // Opening checks the descriptor the kernel reports against the protocol's.
    auto host = drivers::open_hid_host_endpoint("hidapi:1209:e4a5:" + kernel_serial(), "host.hid");
    ASSERT_TRUE(host) << host.status().message();
    ASSERT_EQ((*host)->report_bytes(), 1024U);
    ASSERT_EQ((*device)->report_bytes(), 1024U);
    std::this_thread::sleep_for(100ms);  // usbhid ignores input for ~50 ms after open

    // Device to host: each report intact and in order, one per interrupt poll.
    constexpr int kReports = 40;
    std::vector<MonotonicUs> arrivals;
    std::thread writer([&] {
        for (int n = 0; n < kReports; ++n) {
            std::vector<std::uint8_t> r(1024, 0);
            r[0] = static_cast<std::uint8_t>(ph::ReportId::kStatus);  // an input report of the protocol
            r[1] = static_cast<std::uint8_t>(n);
            r[1023] = static_cast<std::uint8_t>(0xA5 ^ n);
            const auto s = (*device)->send(r, 2000);
            if (!s) std::printf("  hidg send %d: %s\n", n, s.message().c_str());
        }
    });
    std::vector<std::uint8_t> in(1024);
    int received = 0;
    for (int n = 0; n < kReports; ++n) {
        auto got = (*host)->receive(in, 5000);
        if (!got) {
            ADD_FAILURE() << "report " << n << ": " << got.status().message();
            break;
        }
        ASSERT_EQ(*got, 1024U);
        EXPECT_EQ(in[0], static_cast<std::uint8_t>(ph::ReportId::kStatus));
        EXPECT_EQ(in[1], static_cast<std::uint8_t>(n)) << "out of order or lost";
        EXPECT_EQ(in[1023], static_cast<std::uint8_t>(0xA5 ^ n)) << "the report was cut";
        arrivals.push_back(monotonic_now_us());
        ++received;
    }
    writer.join();
    EXPECT_EQ(received, kReports);
    if (arrivals.size() > 2) {
        const double mean_us = static_cast<double>(arrivals.back() - arrivals.front()) /
                               static_cast<double>(arrivals.size() - 1);
        std::printf("  hid: %d reports device->host, %.0f us apart on average\n", received, mean_us);
    }

    // Host to device: output reports over interrupt-OUT, read from hidg0.
    for (int n = 0; n < 5; ++n) {
        std::vector<std::uint8_t> r(1024, 0);
        r[0] = static_cast<std::uint8_t>(ph::ReportId::kCommand);
        r[2] = static_cast<std::uint8_t>(0x40 + n);
        ASSERT_TRUE((*host)->send(r, 2000)) << n;
        std::vector<std::uint8_t> out(1024);
        auto got = (*device)->receive(out, 5000);
        ASSERT_TRUE(got) << "output report " << n << ": " << got.status().message();
        EXPECT_EQ(*got, 1024U);
        EXPECT_EQ(out[0], static_cast<std::uint8_t>(ph::ReportId::kCommand));
        EXPECT_EQ(out[2], 0x40 + n);
    }
}

}  // namespace
}  // namespace emask::kernel
