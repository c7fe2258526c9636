#include "background.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "window.hpp"

namespace emask::tracker::detail {

namespace {

constexpr int kMaxEdge = 2 * (kMaxWindowRadiusPx + 2) + 1;
constexpr double kMinNoiseDn = 0.5;

// Median and lower quartile of a ring edge's few samples without
// data-dependent branches: x is the sample of sorted rank k when
// (#samples < x) <= k < (#samples <= x), which also holds with ties. n^2
// compares, but they vectorise, where a sort mispredicts on every noisy sample.
struct EdgeStats {
    float median = 0;
    float quartile = 0;  // sample of rank (n-1)/4: immune to a neighbour's light on up to 3/4 of the edge
};

EdgeStats edge_stats(const float* v, int n) noexcept {
    const int k = n / 2;
    const int q = (n - 1) / 4;
    float hi = v[0], lo = v[0], qv = v[0];
    for (int i = 0; i < n; ++i) {
        const float x = v[i];
        int lt = 0, le = 0;
        for (int j = 0; j < n; ++j) {
            lt += static_cast<int>(v[j] < x);
            le += static_cast<int>(v[j] <= x);
        }
        hi = (lt <= k && k < le) ? x : hi;
        lo = (lt <= k - 1 && k - 1 < le) ? x : lo;
        qv = (lt <= q && q < le) ? x : qv;
    }
    return {n % 2 == 1 ? hi : 0.5f * (lo + hi), qv};
}

float small_median(const float* v, int n) noexcept { return edge_stats(v, n).median; }

float median_in_place(float* v, int n) noexcept {
    if (n <= 32) return small_median(v, n);
    float* mid = v + n / 2;
    std::nth_element(v, mid, v + n);
    if (n % 2 == 1) return *mid;
    const float upper = *mid;
    const float lower = *std::max_element(v, mid);
    return 0.5f * (lower + upper);
}

}  // namespace

template <typename Pixel>
PlaneBackground estimate_ring_background(const ImageView<Pixel>& image, int cx, int cy, int ring_radius,
                                         bool want_noise) noexcept {
    PlaneBackground bg;
    bg.cx = cx;
    bg.cy = cy;
    const int r = std::clamp(ring_radius, 1, kMaxWindowRadiusPx + 2);
    const int w = image.width();
    const int h = image.height();
    if (image.empty()) return bg;

    // Edge samples: top, bottom, left, right. The corners belong to the rows.
    std::array<std::array<float, kMaxEdge>, 4> edge;  // not zeroed: only count[e] entries are read
    std::array<int, 4> count{};
    const int xa = std::max(cx - r, 0);
    const int xb = std::min(cx + r, w - 1);
    const int ya = std::max(cy - r + 1, 0);
    const int yb = std::min(cy + r - 1, h - 1);
    const int rows[2] = {cy - r, cy + r};
    for (int e = 0; e < 2; ++e) {
        const int y = rows[e];
        if (y < 0 || y >= h) continue;
        const Pixel* p = image.row(y);
        for (int x = xa; x <= xb; ++x) edge[e][count[e]++] = static_cast<float>(p[x]);
    }
    const int cols[2] = {cx - r, cx + r};
    for (int e = 0; e < 2; ++e) {
        const int x = cols[e];
        if (x < 0 || x >= w) continue;
        for (int y = ya; y <= yb; ++y) edge[2 + e][count[2 + e]++] = static_cast<float>(image.at(x, y));
    }

    // Keep a copy for the noise estimate before nth_element reorders.
    std::array<float, 4 * kMaxEdge> all;
    int n_all = 0;
    if (want_noise) {
        for (int e = 0; e < 4; ++e)
            for (int i = 0; i < count[e]; ++i) all[n_all++] = edge[e][i];
    }

    // Level: the mean of the middle two edge medians (exact for a plane, and
    // one edge lit by a neighbouring spot cannot move it). Gradient: from the
    // opposite edges' lower quartiles, which a neighbour's light on part of
    // an edge does not raise (equal-length edges, so the quartile's offset
    // from the mean cancels).
    constexpr int kMinSamples = 3;
    std::array<EdgeStats, 4> st{};
    std::array<bool, 4> have{};
    std::array<float, 4> meds{};
    int n_have = 0;
    for (int e = 0; e < 4; ++e) {
        if (count[e] < kMinSamples) continue;
        st[e] = count[e] <= 32 ? edge_stats(edge[e].data(), count[e])
                               : EdgeStats{median_in_place(edge[e].data(), count[e]), 0};
        if (count[e] > 32) st[e].quartile = st[e].median;
        have[e] = true;
        meds[n_have++] = st[e].median;
    }
    if (n_have == 0) return bg;
    std::sort(meds.begin(), meds.begin() + n_have);
    bg.level =
        n_have >= 3 ? 0.5 * (meds[(n_have - 1) / 2] + meds[n_have / 2]) : 0.5 * (meds[0] + meds[n_have - 1]);
    if (have[0] && have[1]) bg.gy = (st[1].quartile - st[0].quartile) / (2.0 * r);
    if (have[2] && have[3]) bg.gx = (st[3].quartile - st[2].quartile) / (2.0 * r);
    bg.valid = n_have >= 2;

    if (want_noise && n_all > 0) {
        // Residuals about the plane, then the MAD -> sigma for a normal distribution.
        // The saved samples are in edge order; overwrite each with its residual.
        int k = 0;
        for (int e = 0; e < 2; ++e) {
            const int y = rows[e];
            if (y < 0 || y >= h) continue;
            for (int x = xa; x <= xb; ++x, ++k) all[k] = std::fabs(all[k] - static_cast<float>(bg.at(x, y)));
        }
        for (int e = 0; e < 2; ++e) {
            const int x = cols[e];
            if (x < 0 || x >= w) continue;
            for (int y = ya; y <= yb; ++y, ++k) all[k] = std::fabs(all[k] - static_cast<float>(bg.at(x, y)));
        }
        // Integer data never gets below its quantisation noise (0.29 DN RMS).
        bg.noise = std::max(1.4826 * median_in_place(all.data(), k), kMinNoiseDn);
    }
    return bg;
}

template PlaneBackground estimate_ring_background(const ImageView<std::uint8_t>&, int, int, int,
                                                  bool) noexcept;
template PlaneBackground estimate_ring_background(const ImageView<std::uint16_t>&, int, int, int,
                                                  bool) noexcept;

}  // namespace emask::tracker::detail
