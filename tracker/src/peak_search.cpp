#include "peak_search.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "window.hpp"

namespace emask::tracker::detail {

template <typename Pixel>
Peak find_peak(const ImageView<Pixel>& image, double cx, double cy, double radius_px,
               std::span<const Point> excluded, double exclusion_px) noexcept {
    Peak best;
    if (image.empty() || !std::isfinite(cx) || !std::isfinite(cy) || !(radius_px >= 0)) return best;
    const int w = image.width();
    const int h = image.height();
    const int r = static_cast<int>(std::ceil(std::min(radius_px, 1000.0)));
    const int icx = nearest_pixel(cx);
    const int icy = nearest_pixel(cy);
    // Interior pixels only, so that the 3x3 sum never leaves the frame.
    const int x0 = std::max(icx - r, 1);
    const int x1 = std::min(icx + r, w - 2);
    const int y0 = std::max(icy - r, 1);
    const int y1 = std::min(icy + r, h - 2);
    const double r2 = radius_px * radius_px;
    const double e2 = exclusion_px * exclusion_px;
    for (int y = y0; y <= y1; ++y) {
        const Pixel* a = image.row(y - 1);
        const Pixel* b = image.row(y);
        const Pixel* c = image.row(y + 1);
        const double dy = y - cy;
        for (int x = x0; x <= x1; ++x) {
            const double dx = x - cx;
            if (dx * dx + dy * dy > r2) continue;
            const double sum = static_cast<double>(a[x - 1]) + a[x] + a[x + 1] + b[x - 1] + b[x] + b[x + 1] +
                               c[x - 1] + c[x] + c[x + 1];
            if (best.found && sum <= best.sum3x3_dn) continue;
            bool free = true;
            for (const Point& p : excluded) {
                const double ex = x - p.x_px;
                const double ey = y - p.y_px;
                if (ex * ex + ey * ey < e2) {
                    free = false;
                    break;
                }
            }
            if (!free) continue;
            best.found = true;
            best.x = x;
            best.y = y;
            best.sum3x3_dn = sum;
        }
    }
    return best;
}

template Peak find_peak(const ImageView<std::uint8_t>&, double, double, double, std::span<const Point>,
                        double) noexcept;
template Peak find_peak(const ImageView<std::uint16_t>&, double, double, double, std::span<const Point>,
                        double) noexcept;

}  // namespace emask::tracker::detail

namespace emask::tracker::detail {

namespace {
template <typename Pixel>
double sum3x3(const ImageView<Pixel>& image, int x, int y) noexcept {
    double s = 0;
    for (int j = y - 1; j <= y + 1; ++j) {
        const Pixel* r = image.row(j);
        s += static_cast<double>(r[x - 1]) + r[x] + r[x + 1];
    }
    return s;
}
}  // namespace

template <typename Pixel>
Peak climb_to_peak(const ImageView<Pixel>& image, double x, double y, int max_steps) noexcept {
    Peak p;
    if (image.empty() || image.width() < 3 || image.height() < 3 || !std::isfinite(x) || !std::isfinite(y))
        return p;
    int cx = std::clamp(nearest_pixel(x), 1, image.width() - 2);
    int cy = std::clamp(nearest_pixel(y), 1, image.height() - 2);
    double best = sum3x3(image, cx, cy);
    for (int step = 0; step < max_steps; ++step) {
        int bx = cx, by = cy;
        for (int dy = -1; dy <= 1; ++dy) {
            for (int dx = -1; dx <= 1; ++dx) {
                const int nx = cx + dx, ny = cy + dy;
                if ((dx == 0 && dy == 0) || nx < 1 || ny < 1 || nx > image.width() - 2 ||
                    ny > image.height() - 2)
                    continue;
                const double v = sum3x3(image, nx, ny);
                if (v > best) {
                    best = v;
                    bx = nx;
                    by = ny;
                }
            }
        }
        if (bx == cx && by == cy) break;
        cx = bx;
        cy = by;
    }
    p.found = true;
    p.x = cx;
    p.y = cy;
    p.sum3x3_dn = best;
    return p;
}

template Peak climb_to_peak(const ImageView<std::uint8_t>&, double, double, int) noexcept;
template Peak climb_to_peak(const ImageView<std::uint16_t>&, double, double, int) noexcept;

}  // namespace emask::tracker::detail
