// Packed copies of a camera frame for tools (PNG files, previews) and the
// firmware's slow paths. They allocate: never call them per frame in the
// tracking loop, which reads FrameView / LumaView in place.
#pragma once

#include <cstdint>
#include <vector>

#include "emask/drivers/camera.hpp"
#include "emask/drivers/status.hpp"

namespace emask::drivers {

// width * height bytes of luma: the Y plane of YUV formats, the high byte of
// mono16, BT.601 luma of RGB/BGR. Errors: kInvalidArgument (empty view).
Status copy_gray8(const FrameView& frame, std::vector<std::uint8_t>& out);

// width * height 16-bit samples (host order) of a mono16 frame; mono8 is
// widened (v * 257). Errors: kUnsupported for colour formats.
Status copy_gray16(const FrameView& frame, std::vector<std::uint8_t>& out);

// width * height * 3 bytes R, G, B. YUV is converted with BT.601 limited
// range (what V4L2/libcamera YUV from sensors normally is).
Status copy_rgb8(const FrameView& frame, std::vector<std::uint8_t>& out);

}  // namespace emask::drivers
