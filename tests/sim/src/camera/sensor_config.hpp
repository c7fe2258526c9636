// The simulated sensor's configuration rules (what a kernel driver's TRY_FMT
// and control clamping do for a real one). Pure: no I/O.
#pragma once

#include <cstdint>
#include <string>

#include "emask/protocol/sim/camera_wire.hpp"
#include "emask/sim/virtual_camera.hpp"

namespace emask::sim::camera_internal {

// The sensor's info record.
protocol::sim::CameraInfo sensor_info(const SimSensorModel& sensor);

// Readout time for `height_px` rows, rounded up to whole µs.
std::uint32_t readout_us(const SimSensorModel& sensor, std::uint32_t height_px) noexcept;
std::uint32_t bytes_per_pixel(protocol::sim::SimPixelFormat format) noexcept;

// Adjusts `asked` into what the sensor does, with the layout and a note per
// change saying why ('\n'-separated). reply.adjusted says whether anything changed.
protocol::sim::CameraConfigReply validate_config(const SimSensorModel& sensor,
                                                 const protocol::sim::CameraConfigBody& asked);

// Exposure and gain as the sensor will use them at `frame_duration_us`.
protocol::sim::CameraExposureReply clamp_exposure(const SimSensorModel& sensor,
                                                  std::uint32_t frame_duration_us, std::uint32_t exposure_us,
                                                  std::uint32_t gain_milli) noexcept;

// The exposure and gain used when the config leaves them open.
std::uint32_t default_exposure_us(const SimSensorModel& sensor, std::uint32_t frame_duration_us) noexcept;

// Errors name the bad field; empty when the model is usable.
std::string check_sensor_model(const SimSensorModel& sensor);

}  // namespace emask::sim::camera_internal
