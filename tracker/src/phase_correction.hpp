// Pixel-phase ("S-curve") correction of small spots.
//
// Sampling a spot on the pixel grid makes any moment estimator's error a
// periodic function of the spot's sub-pixel phase; for the Gaussian-weighted
// centroid it is negligible above ~1 px RMS width and grows quickly below it
// (numbers in docs/tracker.md). At construction the tracker runs its own
// estimator on noise-free, pixel-integrated Gaussian profiles over a grid of
// widths and phases and tabulates the error; apply() subtracts the
// interpolated error. No allocation: the table is a fixed array.
#pragma once

#include <array>

#include "centroid.hpp"

namespace emask::tracker::detail {

class PhaseCorrection {
public:
    static constexpr int kWidths = 40;  // true RMS widths 0.25, 0.30, ... 2.20 px
    static constexpr int kPhases = 33;  // phases 0, 1/64, ... 0.5 px
    static constexpr double kFirstWidthPx = 0.25;
    static constexpr double kWidthStepPx = 0.05;

    // Tabulates the estimator's error for the given weight policy.
    void build(double weight_factor, double min_weight_sigma_px) noexcept;

    // Error of the estimator at measured width sigma_px and estimated phase
    // (position minus nearest pixel centre), px. 0 outside the table.
    double bias_px(double sigma_px, double phase_px) const noexcept;

    // Subtracts the tabulated error from c's position along each axis, using
    // the per-axis widths.
    void apply(CentroidResult& c) const noexcept;

    // Largest |error| in the table row nearest sigma_px (for the docs/tests).
    double amplitude_px(double sigma_px) const noexcept;

    // The raw estimator run on a noise-free pixel-integrated 1-D Gaussian of
    // true width sigma at sub-pixel position u: returns the estimate, and the
    // measured width through measured_sigma_px.
    static double simulate_1d(double sigma_px, double u_px, double weight_factor, double min_weight_sigma_px,
                              double* measured_sigma_px) noexcept;

private:
    std::array<std::array<double, kPhases>, kWidths> measured_sigma_{};  // what the estimator reports
    std::array<std::array<double, kPhases>, kWidths> bias_{};
    double needed_below_px_ = 0;  // measured widths above this need no correction (< 1e-4 px)
    bool built_ = false;
};

}  // namespace emask::tracker::detail
