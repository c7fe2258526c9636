// Cramér–Rao lower bound on a spot's position for the image model of scene.hpp.
//
// Model over a window of pixels k around the spot:
//   mu_k(theta) = b + N * f_k(x, y [, w])      theta = (x, y, N, b [, w])
// with f_k the pixel-integrated unit-flux profile (spot_model.hpp), N the
// flux in DN, b a locally constant background in DN/pixel, w the width
// (Gaussian sigma or disc radius) when it is estimated too. Noise is treated
// as independent Gaussian with the Poisson+read variance
//   var_k = mu_k / gain + (read_noise_e / gain)^2 [+ 1/12 DN^2 quantisation],
// which gives the Fisher information
//   I_ab = sum_k (d mu_k / d theta_a)(d mu_k / d theta_b) / var_k.
// (The exact Gaussian-likelihood Fisher matrix has an extra term from the
// parameter dependence of var_k, 1/2 sum (d var/d a)(d var/d b)/var^2; it is
// left out, as is standard: relative to the main term it is
// 1/(2 gain^2 var_k) < 1/(2 * the pixel's electron count), and a real
// estimator does not learn the position from the noise level.)
// The bound is the inverse of the full matrix: amplitude, background (and
// width) are nuisance parameters estimated jointly, which costs position
// precision whenever they correlate with it (e.g. near a border, or for a
// window that is not centred).
#pragma once

#include "emask/test_support/spot_model.hpp"

namespace emask::test_support {

struct CrlbModel {
    SpotShape shape = GaussianSpot{};
    double flux_dn = 10000.0;
    double x_px = 0.0;  // true centre
    double y_px = 0.0;
    double background_dn = 0.0;  // photon background at the spot, DN/pixel (has shot noise)
    double gain_e_per_dn = 4.0;
    double read_noise_e = 0.0;
    bool include_quantization = true;  // + 1/12 DN^2 per pixel
    bool shot_noise = true;            // false: read noise (and quantisation) only
    bool estimate_flux = true;
    bool estimate_background = true;
    bool estimate_width = false;
    // Half-size of the square window the information is summed over; 0 = the
    // shape's support (all of the spot's light). Pixels outside
    // [0, frame_width) x [0, frame_height) are excluded when the frame size is > 0.
    int half_window_px = 0;
    int frame_width_px = 0;
    int frame_height_px = 0;
    int disc_supersampling = 16;
};

struct CrlbResult {
    bool valid = false;  // false when the Fisher matrix is singular (e.g. no pixels)
    double sigma_x_px = 0.0;
    double sigma_y_px = 0.0;
    double sigma_flux_dn = 0.0;        // 0 when not estimated
    double sigma_background_dn = 0.0;  // 0 when not estimated
    double sigma_width_px = 0.0;       // 0 when not estimated
};

// The bound for one spot at one position. Throws std::invalid_argument for a
// bad shape (see SpotModel) or gain <= 0.
CrlbResult cramer_rao_bound(const CrlbModel& model);
// Same with a prebuilt model of model.shape (saves rebuilding a disc's table
// when many bounds are needed); `spot` must render model.shape.
CrlbResult cramer_rao_bound(const CrlbModel& model, const SpotModel& spot);

// The bound averaged over sub-pixel phase: the per-axis variance is averaged
// over a phases x phases grid of centres within one pixel around (x_px, y_px)
// (an estimator is evaluated over random phases, so this is the bound to
// compare its mean squared error with). Returns sqrt of the mean variances.
CrlbResult cramer_rao_bound_phase_averaged(const CrlbModel& model, int phases = 8);
CrlbResult cramer_rao_bound_phase_averaged(const CrlbModel& model, const SpotModel& spot, int phases = 8);

}  // namespace emask::test_support
