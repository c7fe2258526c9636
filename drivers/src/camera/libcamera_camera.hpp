// The libcamera backend: libcamera:<index> or libcamera:<camera id>.
// Written against the libcamera 0.0.3 API (Debian 12); see
// docs/drivers.md for what differs in later releases.
#pragma once

#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include "emask/drivers/camera.hpp"

namespace emask::drivers::camera_internal {

// Errors as open_camera(); no such camera gives kNotFound
// "libcamera: no camera '0' (found 0 cameras)". The process shares one
// libcamera CameraManager between all cameras (libcamera allows only one).
Expected<std::unique_ptr<Camera>> open_libcamera_camera(const DeviceUrl& url, std::string_view config_key);

// Every camera libcamera sees (or just `device`: an index or id).
Expected<std::vector<CameraInfo>> list_libcamera_cameras(std::string_view device);

// The libcamera fourcc emask asks for, and back (none: unusable).
std::uint32_t libcamera_fourcc_for(PixelFormat format) noexcept;
std::optional<PixelFormat> pixel_format_from_libcamera(std::uint32_t fourcc) noexcept;

}  // namespace emask::drivers::camera_internal
