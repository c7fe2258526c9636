// Full-frame spot detection: a tiled background/noise map from a sparse
// sample, a single threshold pass that skips dark blocks, row runs joined into
// 8-connected components, and the area / roundness / peak tests that reject
// hot pixels and glints. Survivors are refined by the centroid estimator.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "centroid.hpp"
#include "emask/tracker/image_view.hpp"
#include "emask/tracker/tracker.hpp"

namespace emask::tracker::detail {

struct Detection {
    double x_px = 0, y_px = 0;
    double intensity = 0;  // background-subtracted aperture sum, DN
    double sigma_px = 0;   // RMS width (per axis), px
    double size_px = 0;
    double roundness = 0;
    double snr = 0;
    double background = 0;
    double noise = 0;  // ring noise RMS, DN
    bool clipped = false;
};

class Detector {
public:
    // Allocates: scratch for frames up to max_width x max_height.
    void reserve(int max_width, int max_height, int tile_px, std::size_t max_candidates);
    bool fits(int width, int height) const noexcept { return width <= max_width_ && height <= max_height_; }

    // Detects spots; writes at most out.size() of the brightest into out, in
    // raster order (row of the centroid's pixel, then x). Returns the count.
    // The frame must fit the reserved size (fits()); otherwise returns 0.
    template <typename Pixel>
    std::size_t detect(const ImageView<Pixel>& image, const TrackerConfig& config, std::span<Detection> out,
                       DetectionStats& stats) noexcept;

private:
    struct Run {
        int y = 0, x0 = 0, x1 = 0;
        int parent = 0;
    };
    struct Moments {
        double s = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
        float peak = 0;  // above the background, DN
        int area = 0;
        int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
        void add(const Moments& o) noexcept;
    };

    template <typename Pixel>
    void estimate_tiles(const ImageView<Pixel>& image, int tile_px, double k_sigma) noexcept;
    template <typename Pixel>
    void scan_row(const ImageView<Pixel>& image, int y, int tile_px) noexcept;
    void join_rows(std::size_t prev_begin, std::size_t prev_end, std::size_t cur_begin) noexcept;
    int find(int i) noexcept;

    int max_width_ = 0, max_height_ = 0, tile_px_ = 64;
    int tiles_x_ = 0, tiles_y_ = 0;
    std::vector<float> samples_;
    std::vector<float> tile_bg_, tile_noise_, tile_threshold_;
    std::vector<Run> runs_;
    std::vector<Moments> moments_;
    std::vector<int> order_;
    std::vector<Detection> candidates_;
    std::size_t overflow_ = 0;
};

}  // namespace emask::tracker::detail
