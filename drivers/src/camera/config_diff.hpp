// Wording of validate() adjustments, shared by every camera backend so that
// all of them describe a change the same way.
#pragma once

#include <string>
#include <vector>

#include "emask/drivers/camera.hpp"

namespace emask::drivers::camera_internal {

// One line per field that differs, e.g. "width_px 1000 -> 1024",
// "exposure_us 5000 -> (device default)". Empty when equal.
std::vector<std::string> describe_adjustments(const CameraConfig& asked, const CameraConfig& got);

// "x,y/WxH" for messages.
std::string to_string(const RectPx& rect);

}  // namespace emask::drivers::camera_internal
