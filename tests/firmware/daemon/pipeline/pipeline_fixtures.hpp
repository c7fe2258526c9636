// Test fixtures for the frame paths: synthetic camera frames (Gaussian dots
// on a flat background, or column patterns for slit scans) wrapped as driver
// FrameViews, and sinks that record or count what the pipelines hand out.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <string_view>
#include <vector>

#include "daemon/common/sinks.hpp"
#include "emask/drivers/camera.hpp"

namespace emask::firmware::daemon::test {

struct Dot {
    double x_px = 0;
    double y_px = 0;
    double peak_dn = 200;
    double sigma_px = 1.5;
};

// An 8-bit (or packed RGB) image with a row padding, owning its pixels.
struct TestImage {
    std::uint32_t width_px = 0;
    std::uint32_t height_px = 0;
    std::uint32_t stride_bytes = 0;
    drivers::PixelFormat format = drivers::PixelFormat::kMono8;
    std::vector<std::uint8_t> pixels;

    drivers::FrameView view() const {
        drivers::FrameView v;
        v.format = format;
        v.width_px = width_px;
        v.height_px = height_px;
        v.plane_count = 1;
        v.planes[0] = {pixels.data(), stride_bytes, pixels.size()};
        return v;
    }
};

inline double pixel_fraction(double sigma, double centre, int i) {
    const double k = 1.0 / (std::numbers::sqrt2 * sigma);
    return 0.5 * (std::erf((i + 0.5 - centre) * k) - std::erf((i - 0.5 - centre) * k));
}

// Pixel-integrated Gaussian dots on a flat background, no noise.
inline TestImage dot_frame(std::uint32_t width, std::uint32_t height, const std::vector<Dot>& dots,
                           double background_dn = 10) {
    TestImage img{width, height, width + 8, drivers::PixelFormat::kMono8, {}};
    img.pixels.assign(std::size_t{img.stride_bytes} * height, 0);
    for (std::uint32_t y = 0; y < height; ++y) {
        for (std::uint32_t x = 0; x < width; ++x) {
            double v = background_dn;
            for (const Dot& d : dots) {
                if (std::fabs(x - d.x_px) > 8 * d.sigma_px || std::fabs(y - d.y_px) > 8 * d.sigma_px)
                    continue;
                const double flux = d.peak_dn * 2 * std::numbers::pi * d.sigma_px * d.sigma_px;
                v += flux * pixel_fraction(d.sigma_px, d.x_px, static_cast<int>(x)) *
                     pixel_fraction(d.sigma_px, d.y_px, static_cast<int>(y));
            }
            img.pixels[std::size_t{y} * img.stride_bytes + x] =
                static_cast<std::uint8_t>(std::clamp(std::round(v), 0.0, 255.0));
        }
    }
    return img;
}

// A uniform mono8 frame of one value (slit-scan tests: the value tags the frame).
inline TestImage flat_frame(std::uint32_t width, std::uint32_t height, std::uint8_t value,
                            drivers::PixelFormat format = drivers::PixelFormat::kMono8) {
    const std::uint32_t bytes_per_px = format == drivers::PixelFormat::kRgb888 ? 3
                                       : format == drivers::PixelFormat::kYuyv ? 2
                                                                               : 1;
    TestImage img{width, height, width * bytes_per_px + 4, format, {}};
    img.pixels.assign(std::size_t{img.stride_bytes} * height, value);
    return img;
}

struct PostedFrame {
    protocol::hid::FrameHeader header;
    std::vector<protocol::hid::SpotRecord> spots;
    drivers::MonotonicUs dequeued_us = 0;
    drivers::MonotonicUs tracked_us = 0;
};

// Keeps every frame it accepts; refuses when `refuse` is set.
class RecordingFrameSink final : public FrameSink {
public:
    bool post_frame(const protocol::hid::FrameHeader& header,
                    std::span<const protocol::hid::SpotRecord> spots, drivers::MonotonicUs dequeued_us,
                    drivers::MonotonicUs tracked_us) override {
        ++calls;
        if (refuse) return false;
        frames.push_back({header, {spots.begin(), spots.end()}, dequeued_us, tracked_us});
        return true;
    }
    bool refuse = false;
    int calls = 0;
    std::vector<PostedFrame> frames;
};

// Keeps every append (file name and text); refuses when `refuse` is set.
class RecordingRecordSink final : public RecordSink {
public:
    explicit RecordingRecordSink(std::size_t slot_bytes = 4096) : slot_(slot_bytes) {}
    bool append_record(std::string_view name, std::string_view text) override {
        ++calls;
        if (refuse || text.size() > slot_) return false;
        names.emplace_back(name);
        chunks.emplace_back(text);
        return true;
    }
    std::size_t record_slot_bytes() const noexcept override { return slot_; }
    std::string all_text() const {
        std::string s;
        for (const std::string& c : chunks) s += c;
        return s;
    }
    bool refuse = false;
    int calls = 0;
    std::vector<std::string> names;
    std::vector<std::string> chunks;

private:
    std::size_t slot_;
};

// Allocation-free sinks that only count (no-allocation test, benchmark).
class CountingFrameSink final : public FrameSink {
public:
    bool post_frame(const protocol::hid::FrameHeader&, std::span<const protocol::hid::SpotRecord> spots,
                    drivers::MonotonicUs, drivers::MonotonicUs) override {
        ++frames;
        spots_total += spots.size();
        return true;
    }
    std::uint64_t frames = 0;
    std::uint64_t spots_total = 0;
};

class CountingRecordSink final : public RecordSink {
public:
    bool append_record(std::string_view, std::string_view text) override {
        ++appends;
        bytes += text.size();
        return text.size() <= record_slot_bytes();
    }
    std::size_t record_slot_bytes() const noexcept override { return 64 * 1024; }
    std::uint64_t appends = 0;
    std::uint64_t bytes = 0;
};

}  // namespace emask::firmware::daemon::test
