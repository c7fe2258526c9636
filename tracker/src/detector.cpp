#include "detector.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace emask::tracker::detail {

namespace {

double distance(double dx, double dy) noexcept { return std::sqrt(dx * dx + dy * dy); }

constexpr int kSamplesPerTileSide = 8;  // background/noise samples: an 8 x 8 grid per tile
constexpr int kSkipBlockPx = 16;        // dark-block skip width of the threshold scan, px
constexpr float kMinNoiseDn = 0.5f;     // integer data: quantisation alone is 0.29 DN RMS
constexpr double kDuplicatePx = 1.0;    // refined centroids closer than this are one spot

// Is any of the 16 pixels at p above limit? Eight (or four) pixels per 64-bit
// word: adding (half - limit - 1) to every lane carries into a lane's top bit
// exactly when the lane exceeds limit (lanes below half; bigger limits fall
// back to testing the top bits, then the pixels).
template <typename Pixel>
bool any_above(const Pixel* p, Pixel limit) noexcept {
    constexpr int kLanes = 8 / sizeof(Pixel);
    constexpr std::uint64_t kOnes = sizeof(Pixel) == 1 ? 0x0101010101010101ull : 0x0001000100010001ull;
    constexpr std::uint64_t kTop = sizeof(Pixel) == 1 ? 0x8080808080808080ull : 0x8000800080008000ull;
    constexpr std::uint64_t kHalfMinusOne = sizeof(Pixel) == 1 ? 0x7f : 0x7fff;
    std::uint64_t hit = 0;
    std::uint64_t any_top = 0;
    const std::uint64_t add = limit < kHalfMinusOne ? kOnes * (kHalfMinusOne - limit) : 0;
    for (int k = 0; k < kSkipBlockPx / kLanes; ++k) {
        std::uint64_t v;
        std::memcpy(&v, p + k * kLanes, sizeof v);
        hit |= (v + add) | v;
        any_top |= v;
    }
    if (limit < kHalfMinusOne) return (hit & kTop) != 0;
    if ((any_top & kTop) == 0) return false;  // every lane below half <= limit
    for (int k = 0; k < kSkipBlockPx; ++k)
        if (p[k] > limit) return true;
    return false;
}

float median_of(float* v, std::size_t n) noexcept {
    float* mid = v + n / 2;
    std::nth_element(v, mid, v + n);
    return *mid;
}

struct Shape {
    double x = 0, y = 0, vxx = 0, vyy = 0, vxy = 0, roundness = 0;
};

template <typename M>
Shape shape_of(const M& m) noexcept {
    Shape s;
    if (!(m.s > 0)) return s;
    s.x = m.sx / m.s;
    s.y = m.sy / m.s;
    s.vxx = std::max(m.sxx / m.s - s.x * s.x, 0.0);
    s.vyy = std::max(m.syy / m.s - s.y * s.y, 0.0);
    s.vxy = m.sxy / m.s - s.x * s.y;
    const double tr = s.vxx + s.vyy;
    const double dt = std::sqrt(std::max(0.25 * (s.vxx - s.vyy) * (s.vxx - s.vyy) + s.vxy * s.vxy, 0.0));
    const double l1 = 0.5 * tr + dt;
    const double l2 = std::max(0.5 * tr - dt, 0.0);
    s.roundness = l1 > 0 ? std::sqrt(l2 / l1) : 1.0;
    return s;
}

}  // namespace

void Detector::Moments::add(const Moments& o) noexcept {
    s += o.s;
    sx += o.sx;
    sy += o.sy;
    sxx += o.sxx;
    syy += o.syy;
    sxy += o.sxy;
    peak = std::max(peak, o.peak);
    area += o.area;
    x0 = std::min(x0, o.x0);
    y0 = std::min(y0, o.y0);
    x1 = std::max(x1, o.x1);
    y1 = std::max(y1, o.y1);
}

void Detector::reserve(int max_width, int max_height, int tile_px, std::size_t max_candidates) {
    max_width_ = std::max(max_width, 0);
    max_height_ = std::max(max_height, 0);
    tile_px_ = std::clamp(tile_px, 16, 1024);
    const int tx = (max_width_ + tile_px_ - 1) / tile_px_;
    const int ty = (max_height_ + tile_px_ - 1) / tile_px_;
    const std::size_t tiles = static_cast<std::size_t>(tx) * ty;
    const std::size_t per_tile =
        static_cast<std::size_t>(kSamplesPerTileSide + 1) * (kSamplesPerTileSide + 1);
    samples_.assign(std::max(per_tile, tiles), 0.0f);  // also holds the tile maps for the stats
    tile_bg_.assign(tiles, 0.0f);
    tile_noise_.assign(tiles, 0.0f);
    tile_threshold_.assign(tiles, 0.0f);
    // A run needs a dark pixel after it, so a row holds at most width/2 runs;
    // a real frame of spots has a few per spot row. Keep room for a noisy frame.
    const std::size_t max_runs =
        std::max<std::size_t>(4096, static_cast<std::size_t>(max_width_) * max_height_ / 16);
    runs_.clear();
    runs_.reserve(max_runs);
    moments_.clear();
    moments_.reserve(max_runs);
    order_.clear();
    order_.reserve(std::max<std::size_t>(max_candidates, 16));
    candidates_.clear();
    candidates_.reserve(std::max<std::size_t>(max_candidates, 16));
}

template <typename Pixel>
void Detector::estimate_tiles(const ImageView<Pixel>& image, int tile, double k_sigma) noexcept {
    const int w = image.width();
    const int h = image.height();
    tiles_x_ = (w + tile - 1) / tile;
    tiles_y_ = (h + tile - 1) / tile;
    for (int ty = 0; ty < tiles_y_; ++ty) {
        for (int tx = 0; tx < tiles_x_; ++tx) {
            const int x0 = tx * tile, x1 = std::min(x0 + tile, w);
            const int y0 = ty * tile, y1 = std::min(y0 + tile, h);
            std::size_t n = 0;
            // A sparse grid: spots cover a few percent of a tile, so the median
            // and the MAD of 64 samples are the background and its noise.
            const int step = std::max(tile / kSamplesPerTileSide, 1);
            // Offset the grid by half a step so that small tiles still get samples.
            for (int y = y0 + std::min(step / 2, (y1 - y0) / 2); y < y1; y += step) {
                const Pixel* row = image.row(y);
                for (int x = x0 + std::min(step / 2, (x1 - x0) / 2); x < x1 && n < samples_.size(); x += step)
                    samples_[n++] = static_cast<float>(row[x]);
            }
            const std::size_t t = static_cast<std::size_t>(ty) * tiles_x_ + tx;
            if (n == 0) {
                tile_bg_[t] = 0;
                tile_noise_[t] = kMinNoiseDn;
            } else {
                const float med = median_of(samples_.data(), n);
                for (std::size_t i = 0; i < n; ++i) samples_[i] = std::fabs(samples_[i] - med);
                const float mad = median_of(samples_.data(), n);
                tile_bg_[t] = med;
                tile_noise_[t] = std::max(1.4826f * mad, kMinNoiseDn);
            }
            tile_threshold_[t] = static_cast<float>(tile_bg_[t] + k_sigma * tile_noise_[t]);
        }
    }
}

template <typename Pixel>
void Detector::scan_row(const ImageView<Pixel>& image, int y, int tile) noexcept {
    const Pixel* row = image.row(y);
    const int w = image.width();
    const int ty = y / tile;
    bool open = false;
    Moments m;
    int start = 0;
    auto close = [&](int end_x) {
        open = false;
        if (runs_.size() == runs_.capacity()) {
            ++overflow_;
            return;
        }
        Run r;
        r.y = y;
        r.x0 = start;
        r.x1 = end_x;
        r.parent = static_cast<int>(runs_.size());
        runs_.push_back(r);
        moments_.push_back(m);
    };
    constexpr double kMax = static_cast<double>(std::numeric_limits<Pixel>::max());
    for (int tx = 0; tx < tiles_x_; ++tx) {
        const int xb = tx * tile;
        const int xe = std::min(xb + tile, w);
        const std::size_t t = static_cast<std::size_t>(ty) * tiles_x_ + tx;
        const double thr = tile_threshold_[t];
        const float bg = tile_bg_[t];
        // Integers: v > thr  <=>  v > floor(thr).
        if (thr >= kMax) {
            if (open) close(xb - 1);
            continue;
        }
        const Pixel limit = static_cast<Pixel>(std::max(std::floor(thr), 0.0));
        int x = xb;
        while (x < xe) {
            if (!open && x + kSkipBlockPx <= xe && !any_above(row + x, limit)) {
                x += kSkipBlockPx;
                continue;
            }
            const Pixel v = row[x];
            if (v > limit) {
                if (!open) {
                    open = true;
                    start = x;
                    m = Moments{};
                    m.x0 = m.x1 = x;
                    m.y0 = m.y1 = y;
                }
                const double a = static_cast<double>(v) - bg;
                m.s += a;
                m.sx += a * x;
                m.sy += a * y;
                m.sxx += a * x * x;
                m.syy += a * y * y;
                m.sxy += a * x * y;
                m.peak = std::max(m.peak, static_cast<float>(a));
                m.area += 1;
                m.x1 = x;
            } else if (open) {
                close(x - 1);
            }
            ++x;
        }
    }
    if (open) close(w - 1);
}

int Detector::find(int i) noexcept {
    while (runs_[static_cast<std::size_t>(i)].parent != i) {
        Run& r = runs_[static_cast<std::size_t>(i)];
        r.parent = runs_[static_cast<std::size_t>(r.parent)].parent;  // path halving
        i = r.parent;
    }
    return i;
}

void Detector::join_rows(std::size_t pb, std::size_t pe, std::size_t cb) noexcept {
    std::size_t i = pb;
    std::size_t j = cb;
    const std::size_t ce = runs_.size();
    while (i < pe && j < ce) {
        const Run& p = runs_[i];
        const Run& c = runs_[j];
        if (p.x1 + 1 < c.x0) {
            ++i;
        } else if (c.x1 + 1 < p.x0) {
            ++j;
        } else {
            // 8-connected overlap: join, the root being the earlier run.
            const int a = find(static_cast<int>(i));
            const int b = find(static_cast<int>(j));
            if (a != b) runs_[static_cast<std::size_t>(std::max(a, b))].parent = std::min(a, b);
            if (p.x1 < c.x1) {
                ++i;
            } else {
                ++j;
            }
        }
    }
}

template <typename Pixel>
std::size_t Detector::detect(const ImageView<Pixel>& image, const TrackerConfig& config,
                             std::span<Detection> out, DetectionStats& stats) noexcept {
    stats = DetectionStats{};
    if (image.empty() || !fits(image.width(), image.height()) || out.empty()) return 0;
    const int tile = tile_px_;
    estimate_tiles(image, tile, config.detect_threshold_sigma);
    {
        // Report the medians of the tile maps (reusing the sample scratch).
        const std::size_t tiles = static_cast<std::size_t>(tiles_x_) * tiles_y_;
        const std::size_t n = std::min(tiles, samples_.size());
        std::copy_n(tile_bg_.begin(), n, samples_.begin());
        stats.background_dn = median_of(samples_.data(), n);
        std::copy_n(tile_noise_.begin(), n, samples_.begin());
        stats.noise_dn = median_of(samples_.data(), n);
    }

    runs_.clear();
    moments_.clear();
    overflow_ = 0;
    std::size_t prev_begin = 0, prev_end = 0;
    for (int y = 0; y < image.height(); ++y) {
        const std::size_t cur_begin = runs_.size();
        scan_row(image, y, tile);
        if (prev_end > prev_begin && runs_.size() > cur_begin) join_rows(prev_begin, prev_end, cur_begin);
        prev_begin = cur_begin;
        prev_end = runs_.size();
    }
    stats.overflow_runs = overflow_;
    for (std::size_t i = 0; i < runs_.size(); ++i) {
        const int root = find(static_cast<int>(i));
        if (static_cast<std::size_t>(root) != i) moments_[static_cast<std::size_t>(root)].add(moments_[i]);
    }

    CentroidParams cp;
    cp.fixed_radius_px = config.window_radius_px;
    cp.min_radius_px = config.min_window_radius_px;
    cp.max_radius_px = config.max_window_radius_px;
    cp.weight_factor = config.weight_sigma_factor;
    cp.min_weight_sigma_px = config.min_weight_sigma_px;
    cp.epsilon_px = config.epsilon_px;
    cp.max_iterations = std::max(config.max_iterations, 10);
    cp.want_noise = true;

    candidates_.clear();
    for (std::size_t i = 0; i < runs_.size(); ++i) {
        if (runs_[i].parent != static_cast<int>(i)) continue;
        ++stats.components;
        const Moments& m = moments_[i];
        if (m.area < config.min_area_px || m.area > config.max_area_px) {
            ++stats.rejected_area;
            continue;
        }
        if (!(m.s > 0) || m.peak > config.max_peak_fraction * m.s) {
            ++stats.rejected_peak;
            continue;
        }
        const Shape sh = shape_of(m);
        if (sh.roundness < config.min_roundness) {
            ++stats.rejected_shape;
            continue;
        }
        // The thresholded core underestimates the width; the estimator adapts anyway.
        const double sigma0 =
            std::clamp(1.2 * std::sqrt(0.5 * (sh.vxx + sh.vyy)), config.min_weight_sigma_px, 8.0);
        cp.weight_sigma_px = sigma0;
        cp.max_travel_px = 2.0 + 2.0 * sigma0;
        const CentroidResult c = measure_centroid(image, sh.x, sh.y, cp);
        if (!c.ok || c.snr < config.min_snr) {
            ++stats.rejected_centroid;
            continue;
        }
        // Two components of one spot (a dim ring split by noise) converge together.
        bool duplicate = false;
        for (Detection& d : candidates_) {
            if (distance(d.x_px - c.x_px, d.y_px - c.y_px) < kDuplicatePx) {
                duplicate = true;
                if (c.intensity > d.intensity) {
                    d.x_px = c.x_px;
                    d.y_px = c.y_px;
                    d.intensity = c.intensity;
                }
                break;
            }
        }
        if (duplicate) {
            ++stats.rejected_centroid;
            continue;
        }
        if (candidates_.size() == candidates_.capacity()) {
            ++stats.rejected_centroid;  // more candidates than reserved: counted
            continue;
        }
        Detection d;
        d.x_px = c.x_px;
        d.y_px = c.y_px;
        d.intensity = c.intensity;
        d.sigma_px = c.sigma_px;
        d.size_px = c.size_px;
        d.roundness = c.roundness;
        d.snr = c.snr;
        d.background = c.background.level;
        d.noise = c.background.noise;
        d.clipped = c.clipped;
        candidates_.push_back(d);
    }
    stats.accepted = candidates_.size();

    // Keep the brightest that fit, then order them in raster order.
    std::size_t n = candidates_.size();
    if (n > out.size()) {
        std::partial_sort(candidates_.begin(), candidates_.begin() + static_cast<std::ptrdiff_t>(out.size()),
                          candidates_.end(),
                          [](const Detection& a, const Detection& b) { return a.intensity > b.intensity; });
        n = out.size();
    }
    std::sort(candidates_.begin(), candidates_.begin() + static_cast<std::ptrdiff_t>(n),
              [](const Detection& a, const Detection& b) {
                  const double ra = std::floor(a.y_px + 0.5);
                  const double rb = std::floor(b.y_px + 0.5);
                  if (ra != rb) return ra < rb;
                  return a.x_px < b.x_px;
              });
    std::copy_n(candidates_.begin(), n, out.begin());
    return n;
}

template std::size_t Detector::detect(const ImageView<std::uint8_t>&, const TrackerConfig&,
                                      std::span<Detection>, DetectionStats&) noexcept;
template std::size_t Detector::detect(const ImageView<std::uint16_t>&, const TrackerConfig&,
                                      std::span<Detection>, DetectionStats&) noexcept;

}  // namespace emask::tracker::detail
