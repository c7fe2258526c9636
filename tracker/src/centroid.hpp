// Williams' iterated, intensity-weighted first moment, refined: the window is
// re-centred on the estimate every pass, each pixel's background-subtracted
// value is weighted by a Gaussian centred on the current estimate whose width
// follows the spot's measured size, and the pass repeats until the shift is
// below epsilon. See docs/tracker.md ("Estimator") for why and how well.
#pragma once

#include "background.hpp"
#include "emask/tracker/image_view.hpp"

namespace emask::tracker::detail {

struct CentroidParams {
    int fixed_radius_px = 0;  // window half-size; 0 = ceil(3.5 * weight sigma), clamped below
    int min_radius_px = 2;
    int max_radius_px = 24;
    double weight_sigma_px = 1.5;      // Gaussian weight width to start with, px
    bool adapt_weight = true;          // re-derive the weight from the measured size each pass
    double weight_factor = 1.0;        // weight sigma = factor * measured spot sigma
    double min_weight_sigma_px = 0.8;  // floor of the weight width, px
    double epsilon_px = 0.002;         // stop when a pass moves less than this
    int max_iterations = 10;
    double max_travel_px = 1e9;  // give up when the estimate wanders further from the start
    bool want_noise = true;      // estimate the ring noise (for the SNR) ...
    double noise_dn = 0;         // ... or use this one, DN RMS
    // Use this plane instead of fitting the ring (the tracker's running
    // background of the spot); nullptr = fit the ring.
    const PlaneBackground* background = nullptr;
};

struct CentroidResult {
    bool ok = false;         // positive signal, finite, inside the travel limit
    bool converged = false;  // last shift below epsilon
    double x_px = 0, y_px = 0;
    double weighted_flux = 0;  // sum of w * (I - b), DN
    double intensity = 0;      // sum over the window of (I - b), DN
    // Covariance of the spot (weight deconvolved), px^2, of the pixel-integrated light.
    double cxx = 0, cyy = 0, cxy = 0;
    double sigma_px = 0;   // sqrt of the mean of the principal variances, px
    double size_px = 0;    // RMS radius sqrt(cxx + cyy), px
    double roundness = 0;  // sqrt(minor / major variance) in [0, 1]
    double weight_sigma_px = 0;
    double snr = 0;  // weighted_flux / (noise * sqrt(sum w^2))
    int radius_px = 0;
    int iterations = 0;
    bool clipped = false;  // the window (or the ring) was cut by the frame border
    PlaneBackground background;
    bool background_fitted = false;  // the ring was fitted in this call (else params.background)
};

// Measures the spot nearest (x0_px, y0_px). Never reads outside the frame.
// Returns ok = false for an empty frame, a start outside the frame, no
// positive signal in the window, or a non-finite result.
template <typename Pixel>
CentroidResult measure_centroid(const ImageView<Pixel>& image, double x0_px, double y0_px,
                                const CentroidParams& params) noexcept;

}  // namespace emask::tracker::detail
