// The simulated sensor's adjustment rules (pure).
#include "sensor_config.hpp"

#include <gtest/gtest.h>

namespace emask::sim::camera_internal {
namespace {

namespace ps = emask::protocol::sim;

TEST(SimSensorConfig, DefaultsAreTheFullImx296Frame) {
    const SimSensorModel s;
    const ps::CameraConfigReply r = validate_config(s, ps::CameraConfigBody{});
    EXPECT_EQ(r.config.width_px, 1456U);
    EXPECT_EQ(r.config.height_px, 1088U);
    EXPECT_EQ(r.readout_us, 16103U);                 // 1088 × 14.8 µs, rounded up
    EXPECT_EQ(r.config.frame_duration_us, 16'667U);  // 60 fps fits
    EXPECT_EQ(r.stride_bytes, 1472U);                // 1456 rounded up to 64
    EXPECT_EQ(r.buffer_size_bytes, 1472U * 1088U);
    EXPECT_EQ(r.config.buffer_count, 2U);  // 0 asked: the minimum
    EXPECT_TRUE(r.adjusted);
    EXPECT_FALSE(r.config.has_exposure);
    EXPECT_EQ(default_exposure_us(s, 16'667), 10'000U);
    EXPECT_EQ(default_exposure_us(s, 5'000), 5'000U);
}

TEST(SimSensorConfig, ClampsBothWays) {
    const SimSensorModel s;
    ps::CameraConfigBody b;
    b.width_px = 10;   // below the minimum
    b.height_px = 65;  // odd
    b.frame_duration_us = 5'000'000;
    b.has_exposure = true;
    b.exposure_us = 1;
    b.has_gain = true;
    b.gain_milli = 10;
    b.buffer_count = 4;
    const ps::CameraConfigReply r = validate_config(s, b);
    EXPECT_EQ(r.config.width_px, 64U);
    EXPECT_EQ(r.config.height_px, 64U);
    EXPECT_EQ(r.config.frame_duration_us, 1'000'000U);
    EXPECT_EQ(r.config.exposure_us, 30U);
    EXPECT_EQ(r.config.gain_milli, 1000U);
    EXPECT_EQ(r.config.buffer_count, 4U);
    EXPECT_NE(r.notes.find("analogue_gain: 1.000..16.000"), std::string::npos) << r.notes;
    // Valid requests come back unchanged.
    const ps::CameraConfigReply again = validate_config(s, r.config);
    EXPECT_FALSE(again.adjusted);
    EXPECT_TRUE(again.notes.empty());
}

TEST(SimSensorConfig, RefusesBrokenModels) {
    SimSensorModel s;
    EXPECT_EQ(check_sensor_model(s), "");
    s.max_buffers = 40;
    EXPECT_NE(check_sensor_model(s).find("buffer"), std::string::npos);
    s = SimSensorModel{};
    s.max_frame_duration_us = 1000;
    EXPECT_NE(check_sensor_model(s).find("max_frame_duration_us"), std::string::npos);
}

}  // namespace
}  // namespace emask::sim::camera_internal
