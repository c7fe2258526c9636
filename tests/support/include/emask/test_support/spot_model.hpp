// Pixel-integrated spot profiles with sub-pixel centres.
//
// Coordinates follow emask::tracker: (0,0) is the centre of the top-left
// pixel, so pixel (i, j) covers [i-0.5, i+0.5) x [j-0.5, j+0.5). A profile is
// integrated over each pixel's area, never point-sampled: the Gaussian with
// differences of erf (exact), the disc by supersampling (see DiscSpot).
#pragma once

#include <variant>
#include <vector>

namespace emask::test_support {

// A circular Gaussian spot: what a retroreflective dot looks like through a
// slightly defocused lens.
struct GaussianSpot {
    double sigma_px = 1.8;
};

// A uniform disc of radius radius_px (a punched dot in focus), optionally
// convolved with a Gaussian of blur_sigma_px (lens blur). Integrated over
// each pixel by supersampling: every pixel is split into n x n sub-squares;
// a sharp disc uses the signed distance of each sub-square's centre to the
// edge (linear coverage ramp one sub-square wide, i.e. anti-aliased), a
// blurred one the exact blurred radial profile from a 1-D quadrature table.
struct DiscSpot {
    double radius_px = 2.5;
    double blur_sigma_px = 0.0;
};

using SpotShape = std::variant<GaussianSpot, DiscSpot>;

// A rectangle of pixel values, row-major, covering columns [x0, x0+width)
// and rows [y0, y0+height) of the (unbounded) pixel grid.
struct PixelPatch {
    int x0 = 0;
    int y0 = 0;
    int width = 0;
    int height = 0;
    std::vector<double> values;

    void resize(int x0_px, int y0_px, int width_px, int height_px);
    double at(int x, int y) const { return values[static_cast<std::size_t>((y - y0) * width + (x - x0))]; }
    double& at(int x, int y) { return values[static_cast<std::size_t>((y - y0) * width + (x - x0))]; }
    double sum() const;
};

// Renders one spot shape. Construction precomputes what the shape needs (the
// blurred disc's radial table); integrate() is then cheap and const, so one
// model can serve every spot of that shape in every frame.
class SpotModel {
public:
    // Throws std::invalid_argument for a non-positive sigma or radius, a
    // negative blur, or supersampling outside [1, 64].
    explicit SpotModel(const SpotShape& shape, int supersampling = 16);

    const SpotShape& shape() const noexcept { return shape_; }

    // Half-size of the square around the centre outside which the profile
    // holds less than ~1e-9 of the flux.
    int support_radius_px() const noexcept { return support_radius_px_; }

    // Fills `patch` (resized to the support square around the centre) with
    // the fraction of a unit-flux spot at (cx, cy) that falls on each pixel.
    void integrate(double cx_px, double cy_px, PixelPatch& patch) const;

    // Adds to an existing patch only (no resize): value += flux * fraction,
    // for every pixel of `patch` that the spot's support overlaps.
    void accumulate(double cx_px, double cy_px, double flux, PixelPatch& patch) const;

    // Fraction per pixel and its derivatives with respect to the centre, over
    // the given window (patch geometry is taken from `value` as resized by the
    // caller). Gaussian: analytic; disc: central differences (h = 0.01 px).
    // d_width (may be null) is d/d sigma (Gaussian) or d/d radius (disc).
    void integrate_with_gradient(double cx_px, double cy_px, PixelPatch& value, PixelPatch& d_x,
                                 PixelPatch& d_y, PixelPatch* d_width) const;

    // Fraction of the flux on the pixel under the centre when the centre is
    // on a pixel centre: peak_dn = flux_dn * peak_fraction().
    double peak_fraction() const;

private:
    double disc_profile(double r_px) const;  // sub-sample intensity in [0, 1]
    void integrate_window(double cx_px, double cy_px, PixelPatch& patch) const;

    SpotShape shape_;
    int supersampling_ = 16;
    int support_radius_px_ = 0;
    // Blurred disc: intensity at radius r = table_[r / table_step_px_] (linear interpolation).
    std::vector<double> table_;
    double table_step_px_ = 0.0;
};

}  // namespace emask::test_support
