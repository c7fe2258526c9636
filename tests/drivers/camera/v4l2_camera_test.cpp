// The real V4L2 backend against FakeV4l2Device (a vb2-like fake in this
// process): negotiation, controls, MMAP streaming, drops, errors, states.
#include <gtest/gtest.h>

#include <poll.h>

#include <chrono>

#include "camera/v4l2_camera.hpp"
#include "emask/drivers/camera.hpp"
#include "fake_v4l2_device.hpp"

namespace emask::drivers {
namespace {

using namespace std::chrono_literals;
using testing::FakeV4l2Device;

std::unique_ptr<Camera> open_fake(FakeV4l2Device& dev) {
    auto url = parse_device_url(std::string("v4l2:") + FakeV4l2Device::kPath, "camera.device");
    EXPECT_TRUE(url) << url.status().message();
    auto cam = camera_internal::open_v4l2_camera(*url, "camera.device", dev);
    EXPECT_TRUE(cam) << cam.status().message();
    return cam ? std::move(*cam) : nullptr;
}

// Validates, configures and starts; returns the validated config.
CameraConfig start(Camera& cam, CameraConfig cfg = {}) {
    auto v = cam.validate(cfg);
    EXPECT_TRUE(v) << v.status().message();
    const Status c = cam.configure(cfg);
    EXPECT_TRUE(c) << c.message();
    const Status s = cam.start();
    EXPECT_TRUE(s) << s.message();
    return cfg;
}

TEST(V4l2Camera, AbsentDeviceIsNotFoundNamingDeviceAndKey) {
    FakeV4l2Device dev;
    auto url = parse_device_url("v4l2:/dev/video99", "camera.device");
    ASSERT_TRUE(url);
    auto cam = camera_internal::open_v4l2_camera(*url, "camera.device", dev);
    ASSERT_FALSE(cam);
    EXPECT_EQ(cam.status().code(), StatusCode::kNotFound);
    EXPECT_NE(cam.status().message().find("/dev/video99"), std::string::npos) << cam.status().message();
    EXPECT_NE(cam.status().message().find("camera.device"), std::string::npos) << cam.status().message();
}

TEST(V4l2Camera, DeviceWithoutQuerycapIsNotACaptureDevice) {
    FakeV4l2Device::Options o;
    o.supports_querycap = false;
    FakeV4l2Device dev(o);
    auto url = parse_device_url(std::string("v4l2:") + FakeV4l2Device::kPath, "k");
    auto cam = camera_internal::open_v4l2_camera(*url, "k", dev);
    ASSERT_FALSE(cam);
    EXPECT_EQ(cam.status().code(), StatusCode::kUnsupported);
    EXPECT_NE(cam.status().message().find("not a V4L2 capture device"), std::string::npos);
}

TEST(V4l2Camera, OutputOnlyOrNonStreamingNodesAreRefused) {
    for (std::uint32_t caps : {static_cast<std::uint32_t>(V4L2_CAP_VIDEO_OUTPUT | V4L2_CAP_STREAMING),
                               static_cast<std::uint32_t>(V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_READWRITE)}) {
        FakeV4l2Device::Options o;
        o.capabilities = caps;
        FakeV4l2Device dev(o);
        auto url = parse_device_url(std::string("v4l2:") + FakeV4l2Device::kPath, "k");
        auto cam = camera_internal::open_v4l2_camera(*url, "k", dev);
        ASSERT_FALSE(cam);
        EXPECT_EQ(cam.status().code(), StatusCode::kUnsupported) << cam.status().message();
        EXPECT_NE(cam.status().message().find("Fake camera"), std::string::npos) << cam.status().message();
    }
}

TEST(V4l2Camera, ValidateReportsWhatTheDeviceAdjusted) {
    FakeV4l2Device dev;
    auto cam = open_fake(dev);
    ASSERT_TRUE(cam);
    CameraConfig cfg;
    cfg.width_px = 501;                  // the fake rounds down to even
    cfg.height_px = 2000;                // and clamps to 480
    cfg.format = PixelFormat::kRgb888;   // not offered: YUYV is the convertible fallback
    cfg.frame_duration_us = 20000;       // nearest of 33333 / 16667
    cfg.exposure_us = 12345;             // 100 us units
    cfg.analogue_gain = 300.0F;          // V4L2_CID_GAIN 0..255
    cfg.roi = RectPx{600, 0, 100, 100};  // pushed inside 640 wide bounds
    cfg.buffer_count = 1;                // at least 2
    auto v = cam->validate(cfg);
    ASSERT_TRUE(v) << v.status().message();
    EXPECT_EQ(v->status, ConfigStatus::kAdjusted);
    EXPECT_EQ(cfg.width_px, 500U);
    EXPECT_EQ(cfg.height_px, 480U);
    EXPECT_EQ(cfg.format, PixelFormat::kYuyv);
    EXPECT_EQ(cfg.frame_duration_us, 16667U);
    EXPECT_EQ(cfg.exposure_us, 12300U);
    EXPECT_EQ(cfg.analogue_gain, 255.0F);
    EXPECT_EQ(cfg.roi, (RectPx{540, 0, 100, 100}));
    EXPECT_EQ(cfg.buffer_count, 2U);
    bool mentions_format = false;
    for (const std::string& n : v->notes)
        mentions_format |= n.find("format rgb888 -> yuyv") != std::string::npos;
    EXPECT_TRUE(mentions_format);
    // An adjusted config validates unchanged (idempotent), so configure() takes it.
    CameraConfig again = cfg;
    auto v2 = cam->validate(again);
    ASSERT_TRUE(v2);
    EXPECT_EQ(v2->status, ConfigStatus::kValid);
    EXPECT_EQ(again, cfg);
}

TEST(V4l2Camera, ConfigureRefusesAnUnvalidatedConfig) {
    FakeV4l2Device dev;
    auto cam = open_fake(dev);
    CameraConfig cfg;
    cfg.width_px = 101;
    cfg.height_px = 48;
    const Status s = cam->configure(cfg);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
    EXPECT_NE(s.message().find("configuration needs adjusting (call validate() first): width_px 101 -> 100"),
              std::string::npos)
        << s.message();
    EXPECT_EQ(cam->state(), CameraState::kOpen);
}

TEST(V4l2Camera, MissingControlsAndCropAreReportedNotFaked) {
    FakeV4l2Device::Options o;
    o.has_exposure = false;
    o.has_gain = false;
    o.has_crop = false;
    o.has_timeperframe = false;
    FakeV4l2Device dev(o);
    auto cam = open_fake(dev);
    CameraConfig cfg;
    cfg.exposure_us = 5000;
    cfg.analogue_gain = 2.0F;
    cfg.roi = RectPx{0, 0, 32, 32};
    cfg.frame_duration_us = 10000;
    auto v = cam->validate(cfg);
    ASSERT_TRUE(v);
    EXPECT_FALSE(cfg.exposure_us);
    EXPECT_FALSE(cfg.analogue_gain);
    EXPECT_FALSE(cfg.roi);
    EXPECT_EQ(cfg.frame_duration_us, 0U);
    EXPECT_GE(v->notes.size(), 8U);  // a reason and a diff line for each
    EXPECT_EQ(cam->set_exposure(1000, std::nullopt).code(), StatusCode::kBadState);  // not configured
    ASSERT_TRUE(cam->configure(cfg));
    EXPECT_EQ(cam->set_exposure(1000, std::nullopt).code(), StatusCode::kUnsupported);
}

TEST(V4l2Camera, ConfigureAppliesFormatControlsCropAndBuffers) {
    FakeV4l2Device dev;
    auto cam = open_fake(dev);
    CameraConfig cfg;
    cfg.width_px = 320;
    cfg.height_px = 240;
    cfg.exposure_us = 5000;
    cfg.analogue_gain = 10.0F;
    cfg.frame_duration_us = 16667;
    cfg.roi = RectPx{8, 8, 320, 240};
    cfg.buffer_count = 3;
    ASSERT_TRUE(cam->validate(cfg));
    ASSERT_TRUE(cam->configure(cfg));
    EXPECT_EQ(cam->state(), CameraState::kConfigured);
    EXPECT_EQ(dev.current_fourcc(), static_cast<std::uint32_t>(V4L2_PIX_FMT_GREY));
    EXPECT_EQ(dev.control(V4L2_CID_EXPOSURE_AUTO), V4L2_EXPOSURE_MANUAL);
    EXPECT_EQ(dev.control(V4L2_CID_EXPOSURE_ABSOLUTE), 50);
    EXPECT_EQ(dev.control(V4L2_CID_GAIN), 10);
    EXPECT_EQ(dev.crop().left, 8);
    EXPECT_EQ(dev.crop().width, 320U);
    EXPECT_EQ(dev.buffer_count(), 3U);
    const StreamFormat& sf = cam->stream_format();
    EXPECT_EQ(sf.format, PixelFormat::kMono8);
    EXPECT_EQ(sf.width_px, 320U);
    EXPECT_EQ(sf.height_px, 240U);
    EXPECT_EQ(sf.planes[0].stride_bytes, 320U + 16U);  // the driver's bytesperline, padding included
    EXPECT_EQ(sf.buffer_count, 3U);
    EXPECT_EQ(cam->active_config().exposure_us, 5000U);
    EXPECT_EQ(cam->active_config().frame_duration_us, 16667U);
    EXPECT_EQ(cam->active_config().roi, (RectPx{8, 8, 320, 240}));
}

TEST(V4l2Camera, StreamsFramesInPlaceWithMetadata) {
    FakeV4l2Device dev;
    auto cam = open_fake(dev);
    CameraConfig cfg;
    cfg.exposure_us = 2000;
    start(*cam, cfg);
    EXPECT_TRUE(dev.streaming());
    EXPECT_EQ(dev.queued_count(), 4U);
    EXPECT_EQ(cam->state(), CameraState::kStreaming);
    ASSERT_GE(cam->wait_fd(), 0);

    ASSERT_TRUE(dev.complete(0, 10, false, 0, timeval{100, 500000}));
    pollfd p{cam->wait_fd(), POLLIN, 0};
    EXPECT_EQ(::poll(&p, 1, 0), 1);  // the firmware's poll loop would wake
    auto f = cam->next_frame(100ms);
    ASSERT_TRUE(f) << f.status().message();
    const FrameView& v = f->view();
    EXPECT_EQ(v.width_px, 64U);
    EXPECT_EQ(v.height_px, 48U);
    EXPECT_EQ(v.planes[0].stride_bytes, 80U);
    auto luma = v.luma8();
    ASSERT_TRUE(luma);
    EXPECT_EQ(luma->at(0, 0), 10);
    EXPECT_EQ(luma->at(63, 5), 15);  // row 5
    EXPECT_EQ(luma->at(0, 47), 57);
    const FrameMeta& m = f->meta();
    EXPECT_EQ(m.sequence, 0U);
    EXPECT_EQ(m.dropped_before, 0U);
    EXPECT_EQ(m.timestamp_source, TimestampSource::kStartOfExposure);
    EXPECT_EQ(m.device_time_us, 100'500'000U);
    EXPECT_EQ(m.exposure_us, 2000U);
    EXPECT_EQ(m.mid_exposure_us, 100'500'000U + 1000U);  // SOE + exposure/2
    EXPECT_EQ(cam->frames_held(), 1U);
    EXPECT_EQ(dev.queued_count(), 3U);
    f->release();
    EXPECT_EQ(dev.queued_count(), 4U);  // requeued on release
    EXPECT_EQ(cam->frames_held(), 0U);
}

TEST(V4l2Camera, SequenceGapsAreDropsAndErrorBuffersAreRequeued) {
    FakeV4l2Device dev;
    auto cam = open_fake(dev);
    start(*cam);
    ASSERT_TRUE(dev.complete(7));
    ASSERT_TRUE(dev.complete(8, 0, /*error=*/true));           // corrupt: requeued, its slot becomes a gap
    ASSERT_TRUE(dev.complete(9, 0, false, /*bytesused=*/10));  // short payload: same
    ASSERT_TRUE(dev.complete(12));
    auto a = cam->next_frame(100ms);
    ASSERT_TRUE(a);
    EXPECT_EQ(a->meta().sequence, 7U);
    EXPECT_EQ(a->meta().dropped_before, 0U);  // first frame: no invented drops
    a->release();
    auto b = cam->next_frame(100ms);
    ASSERT_TRUE(b) << b.status().message();
    EXPECT_EQ(b->meta().sequence, 12U);
    EXPECT_EQ(b->meta().dropped_before, 4U);  // 8, 9 (bad) and 10, 11 (never arrived)
    b->release();
    const CameraStats st = cam->stats();
    EXPECT_EQ(st.frames_delivered, 2U);
    EXPECT_EQ(st.frames_dropped, 4U);
    EXPECT_EQ(st.error_buffers, 2U);
    EXPECT_EQ(dev.queued_count(), 4U);
}

TEST(V4l2Camera, NextFrameTimesOutAndReportsBuffersAllHeld) {
    FakeV4l2Device::Options o;
    o.granted_buffers = 2;
    FakeV4l2Device dev(o);
    auto cam = open_fake(dev);
    start(*cam);
    const auto t0 = std::chrono::steady_clock::now();
    auto none = cam->next_frame(30ms);
    const auto waited = std::chrono::steady_clock::now() - t0;
    ASSERT_FALSE(none);
    EXPECT_EQ(none.status().code(), StatusCode::kTimeout);
    EXPECT_GE(waited, 30ms);
    EXPECT_LT(waited, 2s);
    ASSERT_TRUE(dev.complete(0));
    ASSERT_TRUE(dev.complete(1));
    auto a = cam->next_frame(100ms);
    auto b = cam->next_frame(100ms);
    ASSERT_TRUE(a);
    ASSERT_TRUE(b);
    auto c = cam->next_frame(100ms);
    ASSERT_FALSE(c);
    EXPECT_EQ(c.status().code(), StatusCode::kBusy);
    EXPECT_NE(c.status().message().find("held"), std::string::npos);
    // Moving a frame hands over ownership; only the survivor releases.
    Frame moved = std::move(*a);
    EXPECT_FALSE(a->valid());
    EXPECT_TRUE(moved.valid());
    moved = Frame{};
    EXPECT_EQ(dev.queued_count(), 1U);
}

TEST(V4l2Camera, StopKeepsHeldFramesReadableAndRestartRequeuesThem) {
    FakeV4l2Device dev;
    auto cam = open_fake(dev);
    start(*cam);
    ASSERT_TRUE(dev.complete(0, 42));
    auto f = cam->next_frame(100ms);
    ASSERT_TRUE(f);
    ASSERT_TRUE(cam->stop());
    EXPECT_FALSE(dev.streaming());
    EXPECT_EQ(cam->state(), CameraState::kConfigured);
    EXPECT_TRUE(cam->stop());                                                   // idempotent
    EXPECT_EQ(f->view().luma8()->at(1, 0), 42);                                 // still mapped
    EXPECT_EQ(cam->configure(cam->active_config()).code(), StatusCode::kBusy);  // a frame is held
    EXPECT_EQ(cam->next_frame(1ms).status().code(), StatusCode::kBadState);
    f->release();  // not streaming: back to the pool, not queued
    EXPECT_EQ(dev.queued_count(), 0U);
    ASSERT_TRUE(cam->start());
    EXPECT_EQ(dev.queued_count(), 4U);
    ASSERT_TRUE(dev.complete(0));
    auto g = cam->next_frame(100ms);
    ASSERT_TRUE(g);
    EXPECT_EQ(g->meta().dropped_before, 0U);  // the tracker restarts with the stream
}

TEST(V4l2Camera, ReconfigureFreesAndReallocatesBuffers) {
    FakeV4l2Device dev;
    auto cam = open_fake(dev);
    CameraConfig cfg = start(*cam);
    ASSERT_TRUE(cam->stop());
    EXPECT_EQ(cam->start().code(), StatusCode::kOk);
    ASSERT_TRUE(cam->stop());
    cfg.format = PixelFormat::kYuyv;
    ASSERT_TRUE(cam->validate(cfg));
    ASSERT_TRUE(cam->configure(cfg));
    EXPECT_EQ(dev.reqbufs_zero_calls(), 1);
    EXPECT_EQ(dev.current_fourcc(), static_cast<std::uint32_t>(V4L2_PIX_FMT_YUYV));
    ASSERT_TRUE(cam->start());
    ASSERT_TRUE(dev.complete(3, 1));
    auto f = cam->next_frame(100ms);
    ASSERT_TRUE(f);
    EXPECT_EQ(f->view().format, PixelFormat::kYuyv);
    EXPECT_EQ(f->view().luma8()->step_bytes, 2U);
}

TEST(V4l2Camera, VerbsInTheWrongStateAreBadState) {
    FakeV4l2Device dev;
    auto cam = open_fake(dev);
    EXPECT_EQ(cam->start().code(), StatusCode::kBadState);
    EXPECT_EQ(cam->next_frame(1ms).status().code(), StatusCode::kBadState);
    EXPECT_EQ(cam->stop().code(), StatusCode::kBadState);
    EXPECT_EQ(cam->wait_fd(), -1);
    CameraConfig cfg = start(*cam);
    EXPECT_EQ(cam->validate(cfg).status().code(), StatusCode::kBadState);
    EXPECT_EQ(cam->configure(cfg).code(), StatusCode::kBadState);
    EXPECT_EQ(cam->start().code(), StatusCode::kBadState);
    const Status s = cam->start();
    EXPECT_NE(s.message().find("in state streaming"), std::string::npos) << s.message();
}

TEST(V4l2Camera, EndOfFrameAndUntrustedTimestamps) {
    {
        FakeV4l2Device::Options o;
        o.timestamp_flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_EOF;
        FakeV4l2Device dev(o);
        auto cam = open_fake(dev);
        CameraConfig cfg;
        cfg.exposure_us = 4000;
        cfg.readout_us = 10000;
        start(*cam, cfg);
        ASSERT_TRUE(dev.complete(0, 0, false, 0, timeval{10, 0}));
        auto f = cam->next_frame(100ms);
        ASSERT_TRUE(f);
        EXPECT_EQ(f->meta().timestamp_source, TimestampSource::kEndOfFrame);
        EXPECT_EQ(f->meta().mid_exposure_us, 10'000'000U - 10000U - 2000U);
    }
    {
        FakeV4l2Device::Options o;
        o.timestamp_flags = V4L2_BUF_FLAG_TIMESTAMP_COPY;
        FakeV4l2Device dev(o);
        auto cam = open_fake(dev);
        start(*cam);
        ASSERT_TRUE(dev.complete(0, 0, false, 0, timeval{1, 0}));
        const MonotonicUs before = monotonic_now_us();
        auto f = cam->next_frame(100ms);
        ASSERT_TRUE(f);
        EXPECT_EQ(f->meta().timestamp_source, TimestampSource::kReceiveTime);
        EXPECT_EQ(f->meta().device_time_us, 1'000'000U);
        // Dequeue time, minus half the (default 100 x 100 us) exposure.
        EXPECT_GE(f->meta().mid_exposure_us + 5000U, before);
        EXPECT_LE(f->meta().mid_exposure_us, monotonic_now_us());
    }
}

TEST(V4l2Camera, MultiplanarNodesWithSeparateChromaPlanes) {
    FakeV4l2Device::Options o;
    o.multiplanar = true;
    o.formats = {V4L2_PIX_FMT_NV12M};
    FakeV4l2Device dev(o);
    auto cam = open_fake(dev);
    CameraConfig cfg;  // mono8: NV12M gives an in-place luma
    start(*cam, cfg);
    EXPECT_EQ(cam->stream_format().format, PixelFormat::kNv12);
    EXPECT_EQ(cam->stream_format().plane_count, 2U);
    EXPECT_EQ(cam->stream_format().planes[1].buffer_plane, 1U);
    ASSERT_TRUE(dev.complete(0, 20));
    auto f = cam->next_frame(100ms);
    ASSERT_TRUE(f) << f.status().message();
    ASSERT_TRUE(f->view().planes[1].data != nullptr);
    EXPECT_EQ(f->view().planes[1].data[0], 20);  // the chroma plane's own mapping
    EXPECT_EQ(f->view().luma8()->at(0, 3), 23);
}

}  // namespace
}  // namespace emask::drivers
