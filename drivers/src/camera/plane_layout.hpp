// Colour-plane layouts and frame views, shared by the camera backends.
// Pure: unit-tested in tests/drivers/camera/.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "emask/drivers/camera.hpp"

namespace emask::drivers::camera_internal {

// Bytes one row of the first plane needs at `width_px` (no padding).
std::uint32_t min_stride_bytes(PixelFormat format, std::uint32_t width_px) noexcept;

// The layout of a format whose colour planes follow each other in one memory
// plane, derived from the first plane's stride the way V4L2 defines it for
// single-planar formats (YUV420 chroma stride = stride/2, NV12 = stride).
// Errors (kProtocol, i.e. the driver answered nonsense): zero size, a stride
// below min_stride_bytes, or `buffer_size_bytes` too small for the planes.
Expected<StreamFormat> contiguous_layout(PixelFormat format, std::uint32_t width_px, std::uint32_t height_px,
                                         std::uint32_t stride_bytes, std::uint32_t buffer_size_bytes);

// Where each memory plane of one buffer is mapped.
struct MappedPlanes {
    std::array<const std::uint8_t*, 3> base{};
    std::array<std::size_t, 3> size_bytes{};
    std::uint32_t count = 0;
};

// Checks that every colour plane of `format` lies inside `planes`
// (done once per buffer at configure time, so make_view need not).
Status check_fits(const StreamFormat& format, const MappedPlanes& planes);

// The view of one filled buffer; `data_offset` is added per memory plane
// (V4L2 MPLANE data_offset; 0 elsewhere).
FrameView make_view(const StreamFormat& format, const MappedPlanes& planes,
                    const std::array<std::uint32_t, 3>& data_offset = {}) noexcept;

}  // namespace emask::drivers::camera_internal
