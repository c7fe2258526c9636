// The pure parts of the camera backends: fourcc mapping, negotiation
// checks, timestamp flags, control units, layouts, timing and drops.
#include <gtest/gtest.h>

#include <linux/videodev2.h>

#include <array>
#include <thread>
#include <vector>

#include "camera/bounded_ring.hpp"
#include "camera/config_diff.hpp"
#include "camera/frame_timing.hpp"
#include "camera/libcamera_camera.hpp"
#include "camera/plane_layout.hpp"
#include "camera/v4l2_formats.hpp"
#include "emask/drivers/camera.hpp"

namespace emask::drivers::camera_internal {
namespace {

TEST(CameraPixelFormats, RoundTripAndReject) {
    for (PixelFormat f : {PixelFormat::kMono8, PixelFormat::kMono16, PixelFormat::kRgb888,
                          PixelFormat::kBgr888, PixelFormat::kYuyv, PixelFormat::kYuv420, PixelFormat::kNv12})
        EXPECT_EQ(pixel_format_from_string(to_string(f)), f);
    EXPECT_FALSE(pixel_format_from_string("rgb"));
    EXPECT_FALSE(pixel_format_from_string(""));
    EXPECT_EQ(plane_count(PixelFormat::kYuv420), 3U);
    EXPECT_EQ(plane_count(PixelFormat::kNv12), 2U);
    EXPECT_EQ(plane_count(PixelFormat::kYuyv), 1U);
    EXPECT_TRUE(has_luma8(PixelFormat::kYuyv));
    EXPECT_FALSE(has_luma8(PixelFormat::kMono16));
    EXPECT_FALSE(has_luma8(PixelFormat::kRgb888));
}

TEST(CameraV4l2Fourcc, MapsBothWays) {
    EXPECT_EQ(v4l2_fourcc_for(PixelFormat::kMono8), static_cast<std::uint32_t>(V4L2_PIX_FMT_GREY));
    EXPECT_EQ(v4l2_fourcc_for(PixelFormat::kMono16), static_cast<std::uint32_t>(V4L2_PIX_FMT_Y16));
    EXPECT_EQ(v4l2_fourcc_for(PixelFormat::kRgb888), static_cast<std::uint32_t>(V4L2_PIX_FMT_RGB24));
    EXPECT_EQ(v4l2_fourcc_for(PixelFormat::kBgr888), static_cast<std::uint32_t>(V4L2_PIX_FMT_BGR24));
    EXPECT_EQ(pixel_format_from_v4l2(V4L2_PIX_FMT_NV12M), PixelFormat::kNv12);
    EXPECT_EQ(pixel_format_from_v4l2(V4L2_PIX_FMT_YUV420M), PixelFormat::kYuv420);
    EXPECT_FALSE(pixel_format_from_v4l2(V4L2_PIX_FMT_MJPEG));
    EXPECT_EQ(fourcc_to_string(V4L2_PIX_FMT_Y16), "Y16 ");
    EXPECT_EQ(fourcc_to_string(0x01020304), "????");
}

TEST(CameraV4l2Fourcc, ChoosesExactThenInPlaceLumaThenConvertible) {
    const std::vector<std::uint32_t> yuyv_only{V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_MJPEG};
    EXPECT_EQ(choose_v4l2_fourcc(PixelFormat::kMono8, yuyv_only),
              static_cast<std::uint32_t>(V4L2_PIX_FMT_YUYV));
    const std::vector<std::uint32_t> both{V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_GREY};
    EXPECT_EQ(choose_v4l2_fourcc(PixelFormat::kMono8, both), static_cast<std::uint32_t>(V4L2_PIX_FMT_GREY));
    EXPECT_EQ(choose_v4l2_fourcc(PixelFormat::kMono16, both), static_cast<std::uint32_t>(V4L2_PIX_FMT_GREY));
    const std::vector<std::uint32_t> bgr{V4L2_PIX_FMT_BGR24, V4L2_PIX_FMT_YUYV};
    EXPECT_EQ(choose_v4l2_fourcc(PixelFormat::kRgb888, bgr), static_cast<std::uint32_t>(V4L2_PIX_FMT_BGR24));
    const std::vector<std::uint32_t> mjpeg{V4L2_PIX_FMT_MJPEG};
    EXPECT_FALSE(choose_v4l2_fourcc(PixelFormat::kMono8, mjpeg));
}

v4l2_capability caps(std::uint32_t device_caps, bool use_device_caps = true) {
    v4l2_capability c{};
    c.capabilities = device_caps | (use_device_caps ? V4L2_CAP_DEVICE_CAPS : 0U) | V4L2_CAP_VIDEO_OUTPUT;
    c.device_caps = device_caps;
    return c;
}

TEST(CameraV4l2Caps, UsesDeviceCapsAndPrefersSinglePlanar) {
    auto single = check_v4l2_caps(caps(V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING));
    ASSERT_TRUE(single);
    EXPECT_EQ(single->buf_type, static_cast<std::uint32_t>(V4L2_BUF_TYPE_VIDEO_CAPTURE));
    auto both =
        check_v4l2_caps(caps(V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_VIDEO_CAPTURE_MPLANE | V4L2_CAP_STREAMING));
    ASSERT_TRUE(both);
    EXPECT_FALSE(both->multiplanar);
    auto multi = check_v4l2_caps(caps(V4L2_CAP_VIDEO_CAPTURE_MPLANE | V4L2_CAP_STREAMING));
    ASSERT_TRUE(multi);
    EXPECT_TRUE(multi->multiplanar);
    // The whole-device capabilities mention output, but this node is capture only.
    auto out_node = check_v4l2_caps(caps(V4L2_CAP_VIDEO_OUTPUT | V4L2_CAP_STREAMING));
    ASSERT_FALSE(out_node);
    EXPECT_NE(out_node.status().message().find("not a V4L2 capture device"), std::string::npos);
    auto no_streaming = check_v4l2_caps(caps(V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_READWRITE));
    ASSERT_FALSE(no_streaming);
    EXPECT_EQ(no_streaming.status().code(), StatusCode::kUnsupported);
    // Old drivers without DEVICE_CAPS: the capabilities field counts.
    v4l2_capability old{};
    old.capabilities = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
    EXPECT_TRUE(check_v4l2_caps(old));
}

v4l2_format single(std::uint32_t fourcc, std::uint32_t w, std::uint32_t h, std::uint32_t bpl,
                   std::uint32_t size) {
    v4l2_format f{};
    f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    f.fmt.pix = {w, h, fourcc, V4L2_FIELD_NONE, bpl, size, 0, 0, 0, {}, {}, 0};
    return f;
}

TEST(CameraV4l2Negotiation, UsesTheDriversStrideAndChecksSizes) {
    auto grey = stream_format_from_v4l2(single(V4L2_PIX_FMT_GREY, 640, 480, 704, 704 * 480));
    ASSERT_TRUE(grey) << grey.status().message();
    EXPECT_EQ(grey->planes[0].stride_bytes, 704U);
    EXPECT_EQ(grey->planes[0].size_bytes, 704U * 480U);
    EXPECT_EQ(grey->device_fourcc, static_cast<std::uint32_t>(V4L2_PIX_FMT_GREY));
    auto yuv = stream_format_from_v4l2(single(V4L2_PIX_FMT_YUV420, 64, 48, 64, 64 * 48 * 3 / 2));
    ASSERT_TRUE(yuv);
    EXPECT_EQ(yuv->plane_count, 3U);
    EXPECT_EQ(yuv->planes[1].offset_bytes, 64U * 48U);
    EXPECT_EQ(yuv->planes[1].stride_bytes, 32U);
    EXPECT_EQ(yuv->planes[2].offset_bytes, 64U * 48U + 32U * 24U);
    auto nv12 = stream_format_from_v4l2(single(V4L2_PIX_FMT_NV12, 64, 48, 80, 80 * 72));
    ASSERT_TRUE(nv12);
    EXPECT_EQ(nv12->planes[1].stride_bytes, 80U);
    EXPECT_EQ(nv12->planes[1].size_bytes, 80U * 24U);

    EXPECT_EQ(stream_format_from_v4l2(single(V4L2_PIX_FMT_YUYV, 64, 48, 100, 100 * 48)).status().code(),
              StatusCode::kProtocol);  // 100 < 128 bytes per row
    EXPECT_EQ(stream_format_from_v4l2(single(V4L2_PIX_FMT_GREY, 64, 48, 64, 64 * 47)).status().code(),
              StatusCode::kProtocol);  // buffer one row short
    EXPECT_EQ(stream_format_from_v4l2(single(V4L2_PIX_FMT_GREY, 0, 48, 64, 64 * 48)).status().code(),
              StatusCode::kProtocol);
    auto mjpeg = stream_format_from_v4l2(single(V4L2_PIX_FMT_MJPEG, 64, 48, 0, 5000));
    EXPECT_EQ(mjpeg.status().code(), StatusCode::kUnsupported);
    EXPECT_NE(mjpeg.status().message().find("MJPG"), std::string::npos);
    v4l2_format alt = single(V4L2_PIX_FMT_GREY, 64, 48, 64, 64 * 48);
    alt.fmt.pix.field = V4L2_FIELD_ALTERNATE;
    EXPECT_EQ(stream_format_from_v4l2(alt).status().code(), StatusCode::kUnsupported);
}

TEST(CameraV4l2Negotiation, MultiplanarLayouts) {
    v4l2_format f{};
    f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE;
    f.fmt.pix_mp.width = 64;
    f.fmt.pix_mp.height = 48;
    f.fmt.pix_mp.pixelformat = V4L2_PIX_FMT_NV12M;
    f.fmt.pix_mp.num_planes = 2;
    f.fmt.pix_mp.plane_fmt[0] = {64 * 48, 64, {}};
    f.fmt.pix_mp.plane_fmt[1] = {64 * 24, 64, {}};
    auto nv12m = stream_format_from_v4l2(f);
    ASSERT_TRUE(nv12m) << nv12m.status().message();
    EXPECT_EQ(nv12m->planes[1].buffer_plane, 1U);
    EXPECT_EQ(nv12m->planes[1].offset_bytes, 0U);
    f.fmt.pix_mp.plane_fmt[1].sizeimage = 64 * 23;
    EXPECT_EQ(stream_format_from_v4l2(f).status().code(), StatusCode::kProtocol);
    f.fmt.pix_mp.pixelformat = V4L2_PIX_FMT_GREY;
    f.fmt.pix_mp.num_planes = 1;
    f.fmt.pix_mp.plane_fmt[0] = {64 * 48, 64, {}};
    auto grey = stream_format_from_v4l2(f);
    ASSERT_TRUE(grey);
    EXPECT_EQ(grey->plane_count, 1U);
}

TEST(CameraV4l2Timestamps, TypeAndSourceFlags) {
    auto soe = classify_v4l2_timestamp(V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_SOE |
                                       V4L2_BUF_FLAG_DONE);
    EXPECT_TRUE(soe.monotonic);
    EXPECT_EQ(soe.source, TimestampSource::kStartOfExposure);
    auto eof = classify_v4l2_timestamp(V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC);
    EXPECT_TRUE(eof.monotonic);
    EXPECT_EQ(eof.source, TimestampSource::kEndOfFrame);
    EXPECT_FALSE(classify_v4l2_timestamp(V4L2_BUF_FLAG_TIMESTAMP_COPY).monotonic);
    EXPECT_FALSE(classify_v4l2_timestamp(V4L2_BUF_FLAG_TIMESTAMP_UNKNOWN).monotonic);
}

TEST(CameraV4l2Controls, ExposureUnitsAndClamping) {
    EXPECT_EQ(exposure_us_to_v4l2(0), 0);
    EXPECT_EQ(exposure_us_to_v4l2(49), 0);
    EXPECT_EQ(exposure_us_to_v4l2(50), 1);
    EXPECT_EQ(exposure_us_to_v4l2(12345), 123);
    EXPECT_EQ(v4l2_to_exposure_us(123), 12300U);
    EXPECT_EQ(v4l2_to_exposure_us(-5), 0U);
    EXPECT_EQ(clamp_to_control(500, 1, 10000, 1), 500);
    EXPECT_EQ(clamp_to_control(0, 1, 10000, 1), 1);
    EXPECT_EQ(clamp_to_control(20000, 1, 10000, 1), 10000);
    EXPECT_EQ(clamp_to_control(14, 2, 100, 4), 14);  // 2 + 3*4
    EXPECT_EQ(clamp_to_control(15, 2, 100, 4), 14);
    EXPECT_EQ(clamp_to_control(16, 2, 100, 4), 18);
    EXPECT_EQ(clamp_to_control(101, 2, 101, 4), 98);  // 102 would pass max
    EXPECT_EQ(clamp_to_control(7, 10, 5, 1), 10);     // nonsense range: min
}

TEST(CameraV4l2Intervals, NearestDiscreteAndClampedStepwise) {
    FrameIntervals d;
    d.durations_us = {33333, 16667, 66667};
    EXPECT_EQ(choose_frame_duration_us(20000, d), 16667U);
    EXPECT_EQ(choose_frame_duration_us(50000, d), 33333U);
    EXPECT_EQ(choose_frame_duration_us(1000000, d), 66667U);
    FrameIntervals s;
    s.discrete = false;
    s.min_us = 1000;
    s.max_us = 100000;
    s.step_us = 1000;
    EXPECT_EQ(choose_frame_duration_us(500, s), 1000U);
    EXPECT_EQ(choose_frame_duration_us(16667, s), 17000U);
    EXPECT_EQ(choose_frame_duration_us(200000, s), 100000U);
    EXPECT_EQ(fraction_to_us(1, 30), 33333U);
    EXPECT_EQ(fraction_to_us(1001, 30000), 33367U);
    EXPECT_EQ(fraction_to_us(1, 0), 0U);
}

TEST(CameraV4l2Intervals, TimePerFrameIsTheFractionTheDeviceListsNotJustUnderIt) {
    const auto is = [](TimePerFrame t, std::uint32_t n, std::uint32_t d) {
        return t.numerator == n && t.denominator == d;
    };
    EXPECT_TRUE(is(time_per_frame_for_us(33333), 1, 30));  // not 33333/1000000, just under 1/30
    EXPECT_TRUE(is(time_per_frame_for_us(16667), 1, 60));
    EXPECT_TRUE(is(time_per_frame_for_us(8333), 1, 120));
    EXPECT_TRUE(is(time_per_frame_for_us(1000000), 1, 1));
    EXPECT_TRUE(is(time_per_frame_for_us(2000000), 2000000, 1000000));  // 0.5 fps: no 1/N
    EXPECT_TRUE(is(time_per_frame_for_us(33367), 1001, 30000));         // 29.97 fps
    EXPECT_TRUE(is(time_per_frame_for_us(16683), 1001, 60000));         // 59.94 fps
    EXPECT_TRUE(is(time_per_frame_for_us(12345), 12345, 1000000));      // no rate of either family
    EXPECT_TRUE(is(time_per_frame_for_us(0), 0, 1));
    for (std::uint32_t us : {1000U, 8333U, 10000U, 16667U, 33333U, 33367U, 40000U, 66667U, 12345U})
        EXPECT_EQ(fraction_to_us(time_per_frame_for_us(us).numerator, time_per_frame_for_us(us).denominator),
                  us);
}

TEST(CameraRoi, ClampsIntoBounds) {
    const RectPx bounds{0, 0, 640, 480};
    EXPECT_EQ(clamp_rect({10, 10, 100, 100}, bounds), (RectPx{10, 10, 100, 100}));
    EXPECT_EQ(clamp_rect({600, 450, 100, 100}, bounds), (RectPx{540, 380, 100, 100}));
    EXPECT_EQ(clamp_rect({-5, -5, 1000, 1000}, bounds), (RectPx{0, 0, 640, 480}));
    EXPECT_EQ(clamp_rect({0, 0, 10, 10}, RectPx{8, 8, 100, 100}), (RectPx{8, 8, 10, 10}));
}

TEST(CameraMidExposure, FromEachTimestampSource) {
    EXPECT_EQ(mid_exposure_us({1'000'000, TimestampSource::kStartOfExposure, 4000, 9999}), 1'002'000U);
    EXPECT_EQ(mid_exposure_us({1'000'000, TimestampSource::kEndOfFrame, 4000, 0}), 998'000U);
    EXPECT_EQ(mid_exposure_us({1'000'000, TimestampSource::kEndOfFrame, 4000, 30000}), 968'000U);
    EXPECT_EQ(mid_exposure_us({1'000'000, TimestampSource::kReceiveTime, 0, 0}), 1'000'000U);
    EXPECT_EQ(mid_exposure_us({100, TimestampSource::kEndOfFrame, 4000, 0}), 0U);  // no underflow
    EXPECT_EQ(mid_exposure_us({1'000'000, TimestampSource::kStartOfExposure, 3, 0}), 1'000'001U);
}

TEST(CameraSequenceTracker, GapsRepeatsWrapAndRestart) {
    SequenceTracker t;
    auto s = t.next(5);
    EXPECT_EQ(s.sequence, 5U);
    EXPECT_EQ(s.dropped_before, 0U);
    s = t.next(6);
    EXPECT_EQ(s.dropped_before, 0U);
    s = t.next(9);
    EXPECT_EQ(s.sequence, 9U);
    EXPECT_EQ(s.dropped_before, 2U);
    s = t.next(9);  // repeat: a new capture from a counter that restarted there
    EXPECT_EQ(s.sequence, 10U);
    EXPECT_EQ(s.dropped_before, 0U);
    EXPECT_EQ(t.resyncs(), 1U);
    s = t.next(3);  // backwards: resync, not a huge drop
    EXPECT_EQ(s.dropped_before, 0U);
    EXPECT_EQ(s.sequence, 11U);
    EXPECT_EQ(t.resyncs(), 2U);
    s = t.next(4);  // and on from the new count
    EXPECT_EQ(s.sequence, 12U);
    EXPECT_EQ(s.dropped_before, 0U);
    SequenceTracker w;
    (void)w.next(0xfffffffeU);
    s = w.next(1);  // across the 32-bit wrap: ...ffff, 0 were lost
    EXPECT_EQ(s.dropped_before, 2U);
    EXPECT_EQ(s.sequence, 0x100000001ULL);
    w.reset();
    EXPECT_EQ(w.next(100).dropped_before, 0U);
}

TEST(CameraPlaneLayout, ContiguousYuvAndChecks) {
    auto f = contiguous_layout(PixelFormat::kYuv420, 63, 47, 64, 100000);
    ASSERT_TRUE(f);
    EXPECT_EQ(f->planes[1].size_bytes, 32U * 24U);  // odd sizes round the chroma up
    EXPECT_EQ(contiguous_layout(PixelFormat::kYuv420, 64, 48, 62, 100000).status().code(),
              StatusCode::kProtocol);
    EXPECT_EQ(min_stride_bytes(PixelFormat::kYuyv, 5), 12U);
    EXPECT_EQ(min_stride_bytes(PixelFormat::kRgb888, 5), 15U);

    std::vector<std::uint8_t> mem(64 * 72, 7);
    auto nv12 = contiguous_layout(PixelFormat::kNv12, 64, 48, 64, static_cast<std::uint32_t>(mem.size()));
    ASSERT_TRUE(nv12);
    MappedPlanes mp;
    mp.base[0] = mem.data();
    mp.size_bytes[0] = mem.size();
    mp.count = 1;
    EXPECT_TRUE(check_fits(*nv12, mp));
    FrameView v = make_view(*nv12, mp);
    EXPECT_EQ(v.planes[1].data, mem.data() + 64 * 48);
    EXPECT_EQ(v.luma8()->data, mem.data());
    mp.size_bytes[0] = mem.size() - 1;
    EXPECT_FALSE(check_fits(*nv12, mp));
    mp.count = 0;
    EXPECT_FALSE(check_fits(*nv12, mp));
}

TEST(CameraConfigDiff, DescribesEachChangedField) {
    CameraConfig a;
    CameraConfig b = a;
    EXPECT_TRUE(describe_adjustments(a, b).empty());
    a.exposure_us = 5000;
    b.width_px = 640;
    b.roi = RectPx{1, 2, 3, 4};
    const auto d = describe_adjustments(a, b);
    ASSERT_EQ(d.size(), 3U);
    EXPECT_EQ(d[0], "width_px 0 -> 640");
    EXPECT_EQ(d[1], "exposure_us 5000 -> (device default)");
    EXPECT_EQ(d[2], "roi (device default) -> 1,2/3x4");
}

TEST(CameraLibcameraFourcc, DrmNamingIsSwappedForRgb) {
    // libcamera's RGB888 is DRM's: bytes B, G, R in memory.
    EXPECT_EQ(libcamera_fourcc_for(PixelFormat::kRgb888), 0x34324742U);         // 'BG24'
    EXPECT_EQ(libcamera_fourcc_for(PixelFormat::kBgr888), 0x34324752U);         // 'RG24'
    EXPECT_EQ(libcamera_fourcc_for(PixelFormat::kMono8), 0x20203852U);          // 'R8  '
    EXPECT_EQ(pixel_format_from_libcamera(0x20363152U), PixelFormat::kMono16);  // 'R16 '
    EXPECT_FALSE(pixel_format_from_libcamera(0x34325258U));                     // 'XR24'
}

TEST(CameraBoundedRing, FifoOverflowCountedNeverBlocks) {
    BoundedRing<int> r(2);
    EXPECT_TRUE(r.push(1));
    EXPECT_TRUE(r.push(2));
    EXPECT_FALSE(r.push(3));
    EXPECT_EQ(r.take_overflows(), 1U);
    EXPECT_EQ(r.take_overflows(), 0U);
    EXPECT_EQ(r.pop(), 1);
    EXPECT_TRUE(r.push(4));
    EXPECT_EQ(r.pop(), 2);
    EXPECT_EQ(r.pop(), 4);
    EXPECT_FALSE(r.pop());
    // One producer thread, one consumer: every element arrives once, in order.
    BoundedRing<int> shared(8);
    constexpr int kCount = 20000;
    std::thread producer([&] {
        for (int i = 0; i < kCount; ++i) {
            while (!shared.push(i)) std::this_thread::yield();
        }
    });
    int expected = 0;
    while (expected < kCount) {
        if (auto v = shared.pop()) {
            ASSERT_EQ(*v, expected);
            ++expected;
        }
    }
    producer.join();
    EXPECT_EQ(shared.size(), 0U);
}

}  // namespace
}  // namespace emask::drivers::camera_internal
