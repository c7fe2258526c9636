// The real simcam:PATH backend (open_camera) against VirtualCamera, with the
// test renderer: timing, truth file, pixels, controls and faults.
#include <algorithm>
#include <cmath>
#include <map>
#include <thread>

#include "camera_fixture.hpp"
#include "emask/sim/sim_listener.hpp"

namespace emask::sim::testing {
namespace {

using drivers::StatusCode;
using namespace std::chrono_literals;

TEST_F(VirtualCameraTest, FramesComeAtTheConfiguredRateAndMatchTheTruthFile) {
    ASSERT_NO_FATAL_FAILURE(stream());
    const drivers::StreamFormat& f = camera_->stream_format();
    EXPECT_EQ(f.width_px, 320U);
    EXPECT_EQ(f.height_px, 240U);
    EXPECT_EQ(f.planes[0].stride_bytes, 320U);  // already a multiple of 64
    EXPECT_EQ(f.buffer_count, 4U);
    EXPECT_GE(camera_->wait_fd(), 0);

    constexpr int kFrames = 30;
    std::vector<drivers::FrameMeta> metas;
    std::map<std::uint64_t, drivers::MonotonicUs> received_us;
    const auto wall0 = std::chrono::steady_clock::now();
    for (int i = 0; i < kFrames; ++i) {
        drivers::Frame frame = next();
        ASSERT_TRUE(frame);
        const drivers::FrameMeta& m = frame.meta();
        received_us[m.sequence] = drivers::monotonic_now_us();
        const auto luma = frame.view().luma8();
        ASSERT_TRUE(luma);
        const DecodedPixels px = decode_pixels(luma->data);
        // The pixels were rendered for exactly this frame's exposure.
        EXPECT_EQ(px.mid_exposure_us, m.mid_exposure_us);
        EXPECT_EQ(px.exposure_us, 4000U);
        EXPECT_EQ(px.gain_milli, 2000U);
        EXPECT_TRUE(pattern_matches(luma->data, luma->stride_bytes, 320, 240, m.mid_exposure_us));
        EXPECT_EQ(m.timestamp_source, drivers::TimestampSource::kStartOfExposure);
        EXPECT_EQ(m.mid_exposure_us, m.device_time_us + 2000U);
        EXPECT_EQ(m.exposure_us, 4000U);
        EXPECT_FLOAT_EQ(m.analogue_gain, 2.0F);
        EXPECT_EQ(m.dropped_before, 0U);
        EXPECT_EQ(m.sequence, static_cast<std::uint64_t>(i));
        metas.push_back(m);
    }
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    // Sensor time: exactly one frame duration apart.
    for (std::size_t i = 1; i < metas.size(); ++i)
        EXPECT_EQ(metas[i].mid_exposure_us - metas[i - 1].mid_exposure_us, 10'000U);
    // Real time: 30 frames at 100 fps take ~0.3 s (plus start-up); tolerant of a loaded machine.
    EXPECT_GE(wall_s, 0.27);
    EXPECT_LE(wall_s, 1.5);
    // Delivered in real time: the last frame's mid-exposure is in the recent past.
    const drivers::MonotonicUs now = drivers::monotonic_now_us();
    EXPECT_LT(metas.back().mid_exposure_us, now);
    EXPECT_GT(metas.back().mid_exposure_us + 200'000, now);
    ASSERT_TRUE(camera_->stop().is_ok());

    const auto lines = truth();
    for (const drivers::FrameMeta& m : metas) {
        ASSERT_EQ(lines.count(m.sequence), 1U) << "no truth line for sequence " << m.sequence;
        const TruthLine& t = lines.at(m.sequence);
        EXPECT_EQ(t.fate, "delivered");
        EXPECT_EQ(t.mid_exposure_us, m.mid_exposure_us);
        EXPECT_EQ(t.reported_mid_exposure_us, m.mid_exposure_us);
        // Delivered at the end of the readout (240 rows: 3552 us), not before
        // and not a render time later: rendered during the readout.
        EXPECT_EQ(t.ready_us, t.start_us + 4000U + 3552U);
        EXPECT_GE(t.sent_us, t.ready_us);
        EXPECT_GE(received_us.at(m.sequence), t.ready_us);
        EXPECT_LE(t.sent_us, t.ready_us + 100'000U);  // a loaded machine may be late, not by frames
        EXPECT_EQ(t.exposure_us, 4000U);
        EXPECT_DOUBLE_EQ(t.gain, 2.0);
        EXPECT_DOUBLE_EQ(t.angle_rad, world_.turntable.angle_at_rad(t.mid_exposure_us));
        EXPECT_NEAR(t.angle_rad, expected_angle(t.mid_exposure_us), 1e-9);
        EXPECT_NEAR(t.angle_deg, t.angle_rad * 180.0 / 3.14159265358979323846, 1e-9);
        EXPECT_EQ(t.scene, "scan");  // no light on: auto picks scan
        EXPECT_EQ(t.dots_total, 3U);
        // Dot truth comes from the renderer for that exposure: cx of a centred 320-px crop is 159.5.
        EXPECT_NEAR(t.dot0_x, 159.5 + 50.0 * std::cos(t.angle_rad), 1e-3);
        EXPECT_FALSE(t.dot2_visible);
    }
}

TEST_F(VirtualCameraTest, PixelAngleIsTheTruthAngleAtMidExposure) {
    ASSERT_NO_FATAL_FAILURE(stream());
    for (int i = 0; i < 5; ++i) {
        drivers::Frame frame = next();
        ASSERT_TRUE(frame);
        const DecodedPixels px = decode_pixels(frame.view().planes[0].data);
        EXPECT_DOUBLE_EQ(px.angle_rad, world_.turntable.angle_at_rad(frame.meta().mid_exposure_us));
        EXPECT_GT(px.angle_rad, kAngle0Rad);  // the table has turned since it was published
        EXPECT_LT(px.angle_rad, kAngle0Rad + kVelocityRadPerS * 5.0);
    }
}

TEST_F(VirtualCameraTest, ValidateAdjustsLikeARealSensor) {
    ASSERT_NO_FATAL_FAILURE(start_sim());
    ASSERT_NO_FATAL_FAILURE(open());
    drivers::CameraConfig c;
    c.width_px = 1001;                       // -> 1000 (steps of 8)
    c.height_px = 5000;                      // -> 1088
    c.format = drivers::PixelFormat::kYuyv;  // -> mono8
    c.frame_duration_us = 1000;              // -> readout of 1088 rows + blanking
    c.exposure_us = 900'000;                 // -> at most the frame duration
    c.analogue_gain = 40.0F;                 // -> 16
    c.buffer_count = 99;                     // -> 16
    auto v = camera_->validate(c);
    ASSERT_TRUE(v) << v.status().message();
    EXPECT_EQ(v->status, drivers::ConfigStatus::kAdjusted);
    EXPECT_EQ(c.width_px, 1000U);
    EXPECT_EQ(c.height_px, 1088U);
    EXPECT_EQ(c.format, drivers::PixelFormat::kMono8);
    const std::uint32_t min_fd = (1088U * 14800U + 999U) / 1000U + 500U;  // 16103 + 500
    EXPECT_EQ(c.frame_duration_us, min_fd);
    EXPECT_EQ(c.exposure_us, min_fd);
    EXPECT_FLOAT_EQ(*c.analogue_gain, 16.0F);
    EXPECT_EQ(c.buffer_count, 16U);
    std::string notes;
    for (const std::string& n : v->notes) notes += n + "\n";
    EXPECT_NE(notes.find("steps of 8"), std::string::npos) << notes;
    EXPECT_NE(notes.find("at most one frame duration"), std::string::npos) << notes;
    EXPECT_NE(notes.find("no yuyv"), std::string::npos) << notes;

    // Idempotent, and configure() takes only what validates unchanged.
    auto again = camera_->validate(c);
    ASSERT_TRUE(again);
    EXPECT_EQ(again->status, drivers::ConfigStatus::kValid);
    drivers::CameraConfig raw = small_config();
    raw.width_px = 321;
    EXPECT_EQ(camera_->configure(raw).code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(camera_->state(), drivers::CameraState::kOpen);
    EXPECT_EQ(camera_->start().code(), StatusCode::kBadState);
}

// boards/sim-fast's tracking crop: a ROI is read out unscaled, about the
// sensor's centre, and its fewer rows allow a 120 Hz frame.
TEST_F(VirtualCameraTest, RoiIsACentredCropReadOutUnscaledAtItsOwnRate) {
    ASSERT_NO_FATAL_FAILURE(start_sim());
    ASSERT_NO_FATAL_FAILURE(open());
    drivers::CameraConfig c = small_config();
    c.width_px = 1456;  // the sensor size, as [camera] gives it
    c.height_px = 1088;
    c.roi = drivers::RectPx{344, 288, 768, 512};
    c.frame_duration_us = 8333;  // 120 Hz: >= 512 rows x 14.8 us + 500 us = 8078 us
    c.exposure_us = 2000;
    auto v = camera_->validate(c);
    ASSERT_TRUE(v) << v.status().message();
    EXPECT_EQ(v->status, drivers::ConfigStatus::kAdjusted);
    EXPECT_EQ(c.width_px, 768U);
    EXPECT_EQ(c.height_px, 512U);
    EXPECT_EQ(c.roi, (drivers::RectPx{344, 288, 768, 512}));
    EXPECT_EQ(c.frame_duration_us, 8333U);
    std::string notes;
    for (const std::string& n : v->notes) notes += n + "\n";
    EXPECT_NE(notes.find("does not scale a crop"), std::string::npos) << notes;
    auto again = camera_->validate(c);
    ASSERT_TRUE(again);
    EXPECT_EQ(again->status, drivers::ConfigStatus::kValid);

    // Elsewhere on the sensor: moved to the centre, with a note; the size
    // follows the sensor's steps (width in 8s).
    drivers::CameraConfig off = c;
    off.roi = drivers::RectPx{0, 0, 770, 512};
    off.width_px = 770;
    auto moved = camera_->validate(off);
    ASSERT_TRUE(moved);
    EXPECT_EQ(off.roi, (drivers::RectPx{344, 288, 768, 512}));
    std::string moved_notes;
    for (const std::string& n : moved->notes) moved_notes += n + "\n";
    EXPECT_NE(moved_notes.find("crops about its centre"), std::string::npos) << moved_notes;

    // 1088 rows cannot: the frame grows to the full readout.
    drivers::CameraConfig full = small_config();
    full.width_px = 1456;
    full.height_px = 1088;
    full.frame_duration_us = 8333;
    ASSERT_TRUE(camera_->validate(full));
    EXPECT_EQ(full.frame_duration_us, (1088U * 14800U + 999U) / 1000U + 500U);

    ASSERT_TRUE(camera_->configure(c).is_ok());
    EXPECT_EQ(camera_->active_config().roi, c.roi);
    EXPECT_EQ(camera_->stream_format().width_px, 768U);
    EXPECT_EQ(camera_->stream_format().height_px, 512U);
    ASSERT_TRUE(camera_->start().is_ok());
    drivers::MonotonicUs last = 0;
    for (int i = 0; i < 12; ++i) {
        drivers::Frame frame = next();
        ASSERT_TRUE(frame);
        EXPECT_EQ(frame.view().width_px, 768U);
        EXPECT_EQ(frame.view().height_px, 512U);
        EXPECT_TRUE(pattern_matches(frame.view().planes[0].data, frame.view().planes[0].stride_bytes, 768,
                                    512, frame.meta().mid_exposure_us));
        if (i > 0) {
            EXPECT_EQ(frame.meta().mid_exposure_us - last, 8333U);
        }
        last = frame.meta().mid_exposure_us;
    }
    ASSERT_TRUE(camera_->stop().is_ok());
}

TEST_F(VirtualCameraTest, Rgb888FramesHaveAnAlignedStride) {
    drivers::CameraConfig c = small_config();
    c.width_px = 200;  // 600 bytes per row -> 640 (64-byte aligned)
    c.format = drivers::PixelFormat::kRgb888;
    ASSERT_NO_FATAL_FAILURE(stream(c));
    EXPECT_EQ(camera_->stream_format().planes[0].stride_bytes, 640U);
    drivers::Frame frame = next();
    ASSERT_TRUE(frame);
    EXPECT_FALSE(frame.view().luma8());
    const drivers::PlaneView& p = frame.view().planes[0];
    EXPECT_EQ(p.stride_bytes, 640U);
    EXPECT_EQ(decode_pixels(p.data).mid_exposure_us, frame.meta().mid_exposure_us);
    EXPECT_TRUE(pattern_matches(p.data, p.stride_bytes, 600, 240, frame.meta().mid_exposure_us));
}

TEST_F(VirtualCameraTest, ExposureChangeAppliesToLaterFrames) {
    ASSERT_NO_FATAL_FAILURE(stream());
    { drivers::Frame first = next(); }
    ASSERT_TRUE(camera_->set_exposure(2000, 4.0F).is_ok());
    EXPECT_EQ(camera_->active_config().exposure_us, 2000U);
    EXPECT_FLOAT_EQ(*camera_->active_config().analogue_gain, 4.0F);
    int old_frames = 0;
    bool changed = false;
    for (int i = 0; i < 10 && !changed; ++i) {
        drivers::Frame frame = next();
        ASSERT_TRUE(frame);
        const DecodedPixels px = decode_pixels(frame.view().planes[0].data);
        EXPECT_EQ(px.exposure_us, frame.meta().exposure_us);  // the meta says what the pixels used
        EXPECT_EQ(static_cast<long>(px.gain_milli), std::lround(frame.meta().analogue_gain * 1000.0F));
        if (frame.meta().exposure_us == 2000U) {
            changed = true;
            EXPECT_FLOAT_EQ(frame.meta().analogue_gain, 4.0F);
            EXPECT_EQ(frame.meta().mid_exposure_us, frame.meta().device_time_us + 1000U);
        } else {
            EXPECT_EQ(frame.meta().exposure_us, 4000U);
            ++old_frames;
        }
    }
    EXPECT_TRUE(changed);
    EXPECT_LE(old_frames, 5);  // frames already exposing or queued keep the old settings
    // Clamped like validate(): at most one frame duration.
    ASSERT_TRUE(camera_->set_exposure(999'999, std::nullopt).is_ok());
    EXPECT_EQ(camera_->active_config().exposure_us, 10'000U);
    EXPECT_FLOAT_EQ(*camera_->active_config().analogue_gain, 4.0F);
}

TEST_F(VirtualCameraTest, DropFaultMakesSequenceGapsThatAreCounted) {
    world_.faults.camera_drop_pct.store(40.0);
    ASSERT_NO_FATAL_FAILURE(stream());
    std::uint64_t gaps = 0;
    std::vector<std::uint64_t> delivered;
    for (int i = 0; i < 30; ++i) {
        drivers::Frame frame = next();
        ASSERT_TRUE(frame);
        const std::uint64_t expected_seq = delivered.empty() ? 0 : delivered.back() + 1;
        EXPECT_EQ(frame.meta().dropped_before, frame.meta().sequence - expected_seq);
        gaps += frame.meta().dropped_before;
        delivered.push_back(frame.meta().sequence);
    }
    EXPECT_EQ(camera_->stats().frames_dropped, gaps);
    EXPECT_EQ(camera_->stats().frames_delivered, 30U);
    // 40 % of ~50 exposures: certainly some, certainly not most.
    EXPECT_GE(gaps, 5U);
    EXPECT_LE(gaps, 60U);
    ASSERT_TRUE(camera_->stop().is_ok());
    const auto lines = truth();
    std::uint64_t fault_lines = 0;
    for (std::uint64_t s = 0; s <= delivered.back(); ++s) {
        ASSERT_EQ(lines.count(s), 1U);
        const bool was_delivered = std::find(delivered.begin(), delivered.end(), s) != delivered.end();
        EXPECT_EQ(lines.at(s).fate, was_delivered ? "delivered" : "drop-fault") << "sequence " << s;
        fault_lines += was_delivered ? 0 : 1;
    }
    EXPECT_EQ(fault_lines, gaps);
    EXPECT_GE(sim_->stats().dropped_fault, gaps);
}

TEST_F(VirtualCameraTest, TimestampJitterIsBoundedAndTheTruthKeepsTheTrueTime) {
    world_.faults.camera_timestamp_jitter_us.store(300);
    ASSERT_NO_FATAL_FAILURE(stream());
    std::vector<drivers::FrameMeta> metas;
    for (int i = 0; i < 30; ++i) {
        drivers::Frame frame = next();
        ASSERT_TRUE(frame);
        metas.push_back(frame.meta());
    }
    ASSERT_TRUE(camera_->stop().is_ok());
    const auto lines = truth();
    std::int64_t max_error = 0;
    for (const drivers::FrameMeta& m : metas) {
        const TruthLine& t = lines.at(m.sequence);
        const std::int64_t error =
            static_cast<std::int64_t>(m.mid_exposure_us) - static_cast<std::int64_t>(t.mid_exposure_us);
        EXPECT_GE(error, -300);
        EXPECT_LE(error, 300);
        EXPECT_EQ(t.reported_mid_exposure_us, m.mid_exposure_us);
        EXPECT_EQ(t.mid_exposure_us, t.start_us + 2000U);  // the truth is on the frame grid
        max_error = std::max(max_error, std::abs(error));
    }
    EXPECT_GT(max_error, 50);  // 30 uniform draws in ±300 µs: jitter is really applied
}

TEST_F(VirtualCameraTest, StallDeliversNothingUntilItEnds) {
    ASSERT_NO_FATAL_FAILURE(stream());
    drivers::FrameMeta before;
    {
        drivers::Frame f = next();
        ASSERT_TRUE(f);
        before = f.meta();
    }
    const drivers::MonotonicUs until = drivers::monotonic_now_us() + 200'000;
    world_.faults.camera_stall_until_us.store(until);
    // Frames whose exposure started before the stall may still be on their way.
    drivers::FrameMeta after;
    for (int i = 0; i < 10; ++i) {
        drivers::Frame f = next();
        ASSERT_TRUE(f);
        after = f.meta();
        EXPECT_EQ(after.dropped_before, 0U);  // a stalled sensor uses no sequence numbers
        if (after.device_time_us >= until) break;
        before = after;
    }
    ASSERT_GE(after.device_time_us, until);
    EXPECT_LT(after.device_time_us, until + 10'000U);  // the first slot after the stall
    EXPECT_EQ(after.sequence, before.sequence + 1);
    EXPECT_GE(after.device_time_us - before.device_time_us, 150'000U);
    EXPECT_GE(sim_->stats().stalled_frames, 15U);
    EXPECT_LE(sim_->stats().stalled_frames, 25U);
}

TEST_F(VirtualCameraTest, HoldingEveryBufferDropsFramesWithoutDeadlock) {
    ASSERT_NO_FATAL_FAILURE(stream());
    std::vector<drivers::Frame> held;
    for (int i = 0; i < 4; ++i) {
        held.push_back(next());
        ASSERT_TRUE(held.back());
    }
    auto busy = camera_->next_frame(500ms);
    ASSERT_FALSE(busy);
    EXPECT_EQ(busy.status().code(), StatusCode::kBusy);
    std::this_thread::sleep_for(100ms);  // ~10 exposures with nowhere to go
    const std::uint64_t last = held.back().meta().sequence;
    held.clear();
    drivers::Frame f = next();
    ASSERT_TRUE(f);
    EXPECT_GE(f.meta().dropped_before, 5U);
    EXPECT_LE(f.meta().dropped_before, 30U);
    EXPECT_EQ(f.meta().sequence, last + 1 + f.meta().dropped_before);
    f.release();
    EXPECT_GE(sim_->stats().dropped_no_buffer, 5U);
    for (int i = 0; i < 5; ++i) {
        drivers::Frame g = next();
        ASSERT_TRUE(g);
        EXPECT_EQ(g.meta().dropped_before, 0U);
    }
}

TEST_F(VirtualCameraTest, StopAndRestartKeepsWorking) {
    ASSERT_NO_FATAL_FAILURE(stream());
    drivers::Frame held = next();
    ASSERT_TRUE(held);
    ASSERT_TRUE(camera_->stop().is_ok());
    EXPECT_EQ(decode_pixels(held.view().planes[0].data).mid_exposure_us, held.meta().mid_exposure_us);
    held.release();
    ASSERT_TRUE(camera_->start().is_ok());
    for (int i = 0; i < 3; ++i) {
        drivers::Frame f = next();
        ASSERT_TRUE(f);
        EXPECT_EQ(f.meta().sequence, static_cast<std::uint64_t>(i));  // the counter restarts at Start
    }
}

TEST_F(VirtualCameraTest, SimulatorExitGivesDisconnected) {
    ASSERT_NO_FATAL_FAILURE(stream());
    { drivers::Frame f = next(); }
    sim_.reset();
    drivers::Status last;
    for (int i = 0; i < 10; ++i) {  // frames already in the socket come first
        auto f = camera_->next_frame(1000ms);
        if (!f) {
            last = f.status();
            break;
        }
    }
    EXPECT_EQ(last.code(), StatusCode::kDisconnected);
    EXPECT_NE(last.message().find("emask-sim"), std::string::npos) << last.message();
    EXPECT_NE(last.message().find("simcam:"), std::string::npos) << last.message();
}

TEST_F(VirtualCameraTest, WrongOrMissingSocketGivesAClearError) {
    const std::string gpio_path = dir_ + "/gpio.sock";
    auto listener = SimListener::listen(gpio_path, protocol::sim::SimService::kGpio);
    ASSERT_TRUE(listener) << listener.status().message();
    std::thread server([&] { (void)listener->accept(2000); });
    auto url = drivers::parse_device_url("simcam:" + gpio_path, "camera.device");
    ASSERT_TRUE(url);
    auto cam = drivers::open_camera(*url, "camera.device");
    server.join();
    ASSERT_FALSE(cam);
    EXPECT_EQ(cam.status().code(), StatusCode::kProtocol);
    EXPECT_NE(cam.status().message().find("is a simgpio socket, not simcam"), std::string::npos)
        << cam.status().message();
    EXPECT_NE(cam.status().message().find("camera.device"), std::string::npos) << cam.status().message();

    auto none = drivers::parse_device_url("simcam:" + dir_ + "/nothing.sock", "camera.device");
    auto missing = drivers::open_camera(*none, "camera.device");
    ASSERT_FALSE(missing);
    EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
    EXPECT_NE(missing.status().message().find("is emask-sim running"), std::string::npos);
}

TEST_F(VirtualCameraTest, ASecondStreamerIsRefusedAsBusy) {
    ASSERT_NO_FATAL_FAILURE(stream());
    auto url = drivers::parse_device_url("simcam:" + options_.socket_path, "camera.device");
    auto second = drivers::open_camera(*url, "camera.device");
    ASSERT_FALSE(second);
    EXPECT_EQ(second.status().code(), StatusCode::kBusy);
    EXPECT_NE(second.status().message().find("in use"), std::string::npos) << second.status().message();
    drivers::Frame f = next();  // the first one is undisturbed
    EXPECT_TRUE(f);
}

TEST_F(VirtualCameraTest, AutoSceneFollowsTheLights) {
    // Coax light on (continuous, enabled, power line high): tracking scene.
    LightChannelTruth coax;
    coax.enabled = true;
    coax.output_on = true;
    coax.intensity_permille = 800;
    world_.light.set(LightChannel::kCoax, coax);
    world_.gpio.set_level(SimLine::kLightEnable, true, drivers::monotonic_now_us() - 1000);
    ASSERT_NO_FATAL_FAILURE(stream());
    for (int i = 0; i < 3; ++i) {
        drivers::Frame f = next();
        ASSERT_TRUE(f);
        EXPECT_EQ(decode_pixels(f.view().planes[0].data).scene, 1) << "expected tracking";
    }
    ASSERT_TRUE(camera_->stop().is_ok());
    const auto lines = truth();
    ASSERT_FALSE(lines.empty());
    EXPECT_EQ(lines.begin()->second.scene, "tracking");
}

}  // namespace
}  // namespace emask::sim::testing
