#include "view/framebuffer_image.hpp"

#include <filesystem>
#include <system_error>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace emask::host::view {

cv::Mat framebuffer_to_bgr(std::span<const std::uint8_t> rgb, int width_px, int height_px) {
    if (width_px <= 0 || height_px <= 0 ||
        rgb.size() != static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px) * 3)
        return {};
    cv::Mat out(height_px, width_px, CV_8UC3);
    const std::size_t row_bytes = static_cast<std::size_t>(width_px) * 3;
    for (int y = 0; y < height_px; ++y) {
        const std::uint8_t* src = rgb.data() + static_cast<std::size_t>(height_px - 1 - y) * row_bytes;
        std::uint8_t* dst = out.ptr<std::uint8_t>(y);
        for (std::size_t x = 0; x < row_bytes; x += 3) {
            dst[x] = src[x + 2];
            dst[x + 1] = src[x + 1];
            dst[x + 2] = src[x];
        }
    }
    return out;
}

std::optional<std::string> write_png(const std::string& path, const cv::Mat& bgr) {
    if (bgr.empty()) return path + ": nothing to write (the framebuffer could not be read)";
    const std::filesystem::path parent = std::filesystem::path(path).parent_path();
    std::error_code ec;
    if (!parent.empty()) std::filesystem::create_directories(parent, ec);
    bool ok = false;
    try {
        ok = cv::imwrite(path, bgr);
    } catch (const cv::Exception& e) {
        return path + ": cannot write the PNG (" + e.what() + ")";
    }
    if (!ok) return path + ": cannot write the PNG (check the directory and the .png extension)";
    return std::nullopt;
}

}  // namespace emask::host::view
