// Non-owning, stride-aware views of 8- and 16-bit grayscale frames.
//
// The tracker never copies a frame: camera buffers (mmap'ed V4L2 buffers,
// libcamera dmabufs, OpenCV Mats in tools) are wrapped as they are.
//
// Pixel coordinates: (0,0) is the CENTRE of the top-left pixel; x runs right
// and y runs down. The pixel at column i, row j covers [i-0.5, i+0.5) x
// [j-0.5, j+0.5).
#pragma once

#include <cstddef>
#include <cstdint>

namespace emask::tracker {

template <typename Pixel>
class ImageView {
public:
    ImageView() = default;
    // stride_bytes is the distance between the starts of two rows and must be
    // >= width * sizeof(Pixel).
    ImageView(const Pixel* data, int width, int height, std::ptrdiff_t stride_bytes) noexcept
        : data_(reinterpret_cast<const std::uint8_t*>(data)),
          width_(width),
          height_(height),
          stride_(stride_bytes) {}

    int width() const noexcept { return width_; }
    int height() const noexcept { return height_; }
    std::ptrdiff_t stride_bytes() const noexcept { return stride_; }
    bool empty() const noexcept { return data_ == nullptr || width_ <= 0 || height_ <= 0; }

    const Pixel* row(int y) const noexcept { return reinterpret_cast<const Pixel*>(data_ + y * stride_); }
    Pixel at(int x, int y) const noexcept { return row(y)[x]; }

private:
    const std::uint8_t* data_ = nullptr;
    int width_ = 0;
    int height_ = 0;
    std::ptrdiff_t stride_ = 0;
};

using Gray8View = ImageView<std::uint8_t>;
using Gray16View = ImageView<std::uint16_t>;

}  // namespace emask::tracker
