#include "image.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace emask::firmware::daemon::testing {

using drivers::Status;
using drivers::StatusCode;

double Image8::luma(std::uint32_t x, std::uint32_t y) const noexcept {
    const std::uint8_t* p = at(x, y);
    return channels == 1 ? p[0] : 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
}

drivers::Expected<Image8> decode_png8(std::span<const std::uint8_t> png) {
    if (png.empty()) return Status(StatusCode::kProtocol, "PNG: no bytes");
    const cv::Mat raw(1, static_cast<int>(png.size()), CV_8UC1, const_cast<std::uint8_t*>(png.data()));
    const cv::Mat m = cv::imdecode(raw, cv::IMREAD_UNCHANGED);
    if (m.empty()) return Status(StatusCode::kProtocol, "PNG: does not decode");
    if (m.depth() != CV_8U)
        return Status(StatusCode::kProtocol,
                      "PNG: not 8 bits per sample (OpenCV depth " + std::to_string(m.depth()) + ")");
    Image8 img;
    img.width = static_cast<std::uint32_t>(m.cols);
    img.height = static_cast<std::uint32_t>(m.rows);
    img.channels = m.channels() == 1 ? 1 : 3;
    img.data.resize(std::size_t{img.width} * img.height * img.channels);
    for (int r = 0; r < m.rows; ++r) {
        const std::uint8_t* src = m.ptr<std::uint8_t>(r);
        std::uint8_t* dst = &img.data[std::size_t(r) * img.width * img.channels];
        const int n = m.channels();
        for (int c = 0; c < m.cols; ++c) {
            if (n == 1) {
                dst[c] = src[c];
            } else {  // BGR or BGRA
                dst[c * 3 + 0] = src[c * n + 2];
                dst[c * 3 + 1] = src[c * n + 1];
                dst[c * 3 + 2] = src[c * n + 0];
            }
        }
    }
    return img;
}

drivers::Expected<std::vector<std::uint8_t>> encode_png8(const Image8& image) {
    if (image.width == 0 || image.height == 0 || (image.channels != 1 && image.channels != 3) ||
        image.data.size() != std::size_t{image.width} * image.height * image.channels)
        return Status(StatusCode::kInvalidArgument, "encode_png8: size and data disagree");
    cv::Mat m(static_cast<int>(image.height), static_cast<int>(image.width),
              image.channels == 1 ? CV_8UC1 : CV_8UC3);
    for (std::uint32_t r = 0; r < image.height; ++r) {
        std::uint8_t* dst = m.ptr<std::uint8_t>(static_cast<int>(r));
        const std::uint8_t* src = image.at(0, r);
        for (std::uint32_t c = 0; c < image.width; ++c) {
            if (image.channels == 1) {
                dst[c] = src[c];
            } else {
                dst[c * 3 + 0] = src[c * 3 + 2];
                dst[c * 3 + 1] = src[c * 3 + 1];
                dst[c * 3 + 2] = src[c * 3 + 0];
            }
        }
    }
    std::vector<std::uint8_t> out;
    if (!cv::imencode(".png", m, out)) return Status(StatusCode::kIo, "encode_png8: OpenCV failed");
    return out;
}

}  // namespace emask::firmware::daemon::testing
