#include "camera/plane_layout.hpp"

#include <string>

namespace emask::drivers::camera_internal {
namespace {

Status protocol(const std::string& why) { return Status(StatusCode::kProtocol, why); }

}  // namespace

std::uint32_t min_stride_bytes(PixelFormat format, std::uint32_t width_px) noexcept {
    switch (format) {
        case PixelFormat::kMono8:
        case PixelFormat::kYuv420:
        case PixelFormat::kNv12: return width_px;
        case PixelFormat::kMono16: return width_px * 2U;
        case PixelFormat::kYuyv: return ((width_px + 1U) / 2U) * 4U;
        case PixelFormat::kRgb888:
        case PixelFormat::kBgr888: return width_px * 3U;
    }
    return width_px;
}

Expected<StreamFormat> contiguous_layout(PixelFormat format, std::uint32_t width_px, std::uint32_t height_px,
                                         std::uint32_t stride_bytes, std::uint32_t buffer_size_bytes) {
    if (width_px == 0 || height_px == 0)
        return protocol("the device reported a zero frame size " + std::to_string(width_px) + "x" +
                        std::to_string(height_px));
    const std::uint32_t need = min_stride_bytes(format, width_px);
    if (stride_bytes < need)
        return protocol("the device reported bytesperline " + std::to_string(stride_bytes) + " < " +
                        std::to_string(need) + " needed for " + std::to_string(width_px) + " px of " +
                        to_string(format));
    StreamFormat f;
    f.format = format;
    f.width_px = width_px;
    f.height_px = height_px;
    f.plane_count = plane_count(format);
    const std::uint64_t luma = static_cast<std::uint64_t>(stride_bytes) * height_px;
    const std::uint32_t chroma_rows = (height_px + 1U) / 2U;
    std::uint64_t total = luma;
    f.planes[0] = {0, 0, stride_bytes, static_cast<std::uint32_t>(luma)};
    if (format == PixelFormat::kNv12) {
        const std::uint64_t uv = static_cast<std::uint64_t>(stride_bytes) * chroma_rows;
        f.planes[1] = {0, static_cast<std::uint32_t>(luma), stride_bytes, static_cast<std::uint32_t>(uv)};
        total += uv;
    } else if (format == PixelFormat::kYuv420) {
        const std::uint32_t cstride = stride_bytes / 2U;
        if (cstride < (width_px + 1U) / 2U) return protocol("YUV420 stride too small for its chroma planes");
        const std::uint64_t c = static_cast<std::uint64_t>(cstride) * chroma_rows;
        f.planes[1] = {0, static_cast<std::uint32_t>(luma), cstride, static_cast<std::uint32_t>(c)};
        f.planes[2] = {0, static_cast<std::uint32_t>(luma + c), cstride, static_cast<std::uint32_t>(c)};
        total += 2U * c;
    }
    if (total > buffer_size_bytes)
        return protocol("the device reported a buffer of " + std::to_string(buffer_size_bytes) + " bytes, " +
                        std::to_string(total) + " needed for " + std::to_string(width_px) + "x" +
                        std::to_string(height_px) + " " + to_string(format) + " at stride " +
                        std::to_string(stride_bytes));
    return f;
}

Status check_fits(const StreamFormat& format, const MappedPlanes& planes) {
    for (std::uint32_t i = 0; i < format.plane_count; ++i) {
        const PlaneLayout& p = format.planes[i];
        if (p.buffer_plane >= planes.count || planes.base[p.buffer_plane] == nullptr)
            return protocol("colour plane " + std::to_string(i) + " refers to missing memory plane " +
                            std::to_string(p.buffer_plane));
        const std::uint64_t end = static_cast<std::uint64_t>(p.offset_bytes) + p.size_bytes;
        if (end > planes.size_bytes[p.buffer_plane])
            return protocol("colour plane " + std::to_string(i) + " ends at byte " + std::to_string(end) +
                            " beyond its mapped memory plane of " +
                            std::to_string(planes.size_bytes[p.buffer_plane]) + " bytes");
    }
    return Status::ok();
}

FrameView make_view(const StreamFormat& format, const MappedPlanes& planes,
                    const std::array<std::uint32_t, 3>& data_offset) noexcept {
    FrameView v;
    v.format = format.format;
    v.width_px = format.width_px;
    v.height_px = format.height_px;
    v.plane_count = format.plane_count;
    for (std::uint32_t i = 0; i < format.plane_count && i < v.planes.size(); ++i) {
        const PlaneLayout& p = format.planes[i];
        const std::uint32_t mem = p.buffer_plane < planes.base.size() ? p.buffer_plane : 0U;
        const std::size_t offset = static_cast<std::size_t>(p.offset_bytes) + data_offset[mem];
        if (planes.base[mem] == nullptr || offset + p.size_bytes > planes.size_bytes[mem]) continue;
        v.planes[i].data = planes.base[mem] + offset;
        v.planes[i].stride_bytes = p.stride_bytes;
        v.planes[i].size_bytes = p.size_bytes;
    }
    return v;
}

}  // namespace emask::drivers::camera_internal
