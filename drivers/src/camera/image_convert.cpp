#include <algorithm>
#include <cstring>
#include <string>

#include "emask/drivers/camera/convert.hpp"

namespace emask::drivers {
namespace {

Status check_view(const FrameView& f) {
    if (f.width_px == 0 || f.height_px == 0 || f.plane_count == 0)
        return Status(StatusCode::kInvalidArgument, "convert: empty frame view");
    for (std::uint32_t i = 0; i < f.plane_count; ++i) {
        if (f.planes[i].data == nullptr)
            return Status(StatusCode::kInvalidArgument,
                          "convert: plane " + std::to_string(i) + " is not mapped");
    }
    return Status::ok();
}

const std::uint8_t* row(const PlaneView& p, std::uint32_t y) {
    return p.data + static_cast<std::size_t>(y) * p.stride_bytes;
}

std::uint8_t clip(int v) { return static_cast<std::uint8_t>(std::clamp(v, 0, 255)); }

// BT.601, limited range, integer form.
void yuv_to_rgb(int y, int u, int v, std::uint8_t* out) {
    const int c = 298 * (y - 16);
    const int d = u - 128;
    const int e = v - 128;
    out[0] = clip((c + 409 * e + 128) >> 8);
    out[1] = clip((c - 100 * d - 208 * e + 128) >> 8);
    out[2] = clip((c + 516 * d + 128) >> 8);
}

std::uint8_t rgb_to_luma(int r, int g, int b) {
    return static_cast<std::uint8_t>((77 * r + 150 * g + 29 * b) >> 8);
}

std::uint16_t load16(const std::uint8_t* p) {
    std::uint16_t v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

}  // namespace

Status copy_gray8(const FrameView& f, std::vector<std::uint8_t>& out) {
    if (Status s = check_view(f); !s) return s;
    out.resize(static_cast<std::size_t>(f.width_px) * f.height_px);
    std::uint8_t* dst = out.data();
    for (std::uint32_t y = 0; y < f.height_px; ++y) {
        const std::uint8_t* src = row(f.planes[0], y);
        for (std::uint32_t x = 0; x < f.width_px; ++x) {
            switch (f.format) {
                case PixelFormat::kMono8:
                case PixelFormat::kYuv420:
                case PixelFormat::kNv12: *dst++ = src[x]; break;
                case PixelFormat::kYuyv: *dst++ = src[2U * x]; break;
                case PixelFormat::kMono16:
                    *dst++ = static_cast<std::uint8_t>(load16(src + 2U * x) >> 8);
                    break;
                case PixelFormat::kRgb888:
                    *dst++ = rgb_to_luma(src[3U * x], src[3U * x + 1], src[3U * x + 2]);
                    break;
                case PixelFormat::kBgr888:
                    *dst++ = rgb_to_luma(src[3U * x + 2], src[3U * x + 1], src[3U * x]);
                    break;
            }
        }
    }
    return Status::ok();
}

Status copy_gray16(const FrameView& f, std::vector<std::uint8_t>& out) {
    if (Status s = check_view(f); !s) return s;
    if (f.format != PixelFormat::kMono16 && f.format != PixelFormat::kMono8)
        return Status(StatusCode::kUnsupported, std::string("convert: no 16-bit grey from ") +
                                                    to_string(f.format) + " (use copy_gray8)");
    out.resize(static_cast<std::size_t>(f.width_px) * f.height_px * 2U);
    std::uint8_t* dst = out.data();
    for (std::uint32_t y = 0; y < f.height_px; ++y) {
        const std::uint8_t* src = row(f.planes[0], y);
        if (f.format == PixelFormat::kMono16) {
            std::memcpy(dst, src, static_cast<std::size_t>(f.width_px) * 2U);
            dst += static_cast<std::size_t>(f.width_px) * 2U;
            continue;
        }
        for (std::uint32_t x = 0; x < f.width_px; ++x) {
            const auto v = static_cast<std::uint16_t>(src[x] * 257U);
            std::memcpy(dst, &v, sizeof v);
            dst += 2;
        }
    }
    return Status::ok();
}

Status copy_rgb8(const FrameView& f, std::vector<std::uint8_t>& out) {
    if (Status s = check_view(f); !s) return s;
    out.resize(static_cast<std::size_t>(f.width_px) * f.height_px * 3U);
    std::uint8_t* dst = out.data();
    for (std::uint32_t y = 0; y < f.height_px; ++y) {
        const std::uint8_t* src = row(f.planes[0], y);
        for (std::uint32_t x = 0; x < f.width_px; ++x, dst += 3) {
            switch (f.format) {
                case PixelFormat::kMono8: dst[0] = dst[1] = dst[2] = src[x]; break;
                case PixelFormat::kMono16:
                    dst[0] = dst[1] = dst[2] = static_cast<std::uint8_t>(load16(src + 2U * x) >> 8);
                    break;
                case PixelFormat::kRgb888: std::memcpy(dst, src + 3U * x, 3); break;
                case PixelFormat::kBgr888:
                    dst[0] = src[3U * x + 2];
                    dst[1] = src[3U * x + 1];
                    dst[2] = src[3U * x];
                    break;
                case PixelFormat::kYuyv: {
                    const std::uint8_t* pair = src + 4U * (x / 2U);
                    yuv_to_rgb(src[2U * x], pair[1], pair[3], dst);
                    break;
                }
                case PixelFormat::kYuv420: {
                    const std::uint8_t u = row(f.planes[1], y / 2U)[x / 2U];
                    const std::uint8_t v = row(f.planes[2], y / 2U)[x / 2U];
                    yuv_to_rgb(src[x], u, v, dst);
                    break;
                }
                case PixelFormat::kNv12: {
                    const std::uint8_t* uv = row(f.planes[1], y / 2U) + 2U * (x / 2U);
                    yuv_to_rgb(src[x], uv[0], uv[1], dst);
                    break;
                }
            }
        }
    }
    return Status::ok();
}

}  // namespace emask::drivers
