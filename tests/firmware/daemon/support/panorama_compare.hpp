// How well a panorama fetched from the appliance matches the simulated
// subject's cylindrical truth.
//
// Mapping (docs/simulation.md "Cylindrical truth", the same as
// tests/firmware/slitscan/sim_accuracy_test.cpp): panorama column k holds
// turntable angle k * 360 / N and shows subject angle -k * 360 / N, i.e.
// truth column c (of C) is panorama column (N - c * N / C) mod N. Panorama
// rows are camera rows: a truth texel at height Y and radius R is seen by
// the slit at image row v = cy - f * Y / (D - R).
#pragma once

#include <cstdint>
#include <vector>

#include "image.hpp"
#include "sim_truth.hpp"

namespace emask::firmware::daemon::testing {

struct SlitCamera {
    double focal_px = 3400;       // px_per_mm * camera_distance_mm
    double cy_px = 543.5;         // principal row, in panorama rows
    double distance_mm = 1000.0;  // camera to axis
};

struct PanoramaComparison {
    std::size_t samples = 0;   // truth texels compared (in filled columns, on the surface, in view)
    int best_shift = 0;        // columns, the integer shift with the best NCC
    double shift_columns = 0;  // sub-column peak (parabola through the best and its neighbours)
    double best_ncc = 0;       // normalised cross-correlation at best_shift
    double ncc_at_zero = 0;
    double unmirrored_ncc = 0;  // the wrong convention (column c <-> c), as a control
    double psnr_db = 0;         // at shift 0, after one least-squares gain
};

// Compares `panorama` (gray or RGB; width = its column count N) against the
// truth over shifts -max_shift..max_shift. `filled[k]` says which columns
// to use (empty: all). With a gray panorama the truth's luma is compared.
PanoramaComparison compare_panorama(const Image8& panorama, const std::vector<bool>& filled,
                                    const CylinderTruth& truth, const SlitCamera& camera, int max_shift);

// The filled columns of a panorama mask image (a column counts as filled
// when any of its pixels is non-zero). The mask may be N x 1 or N x rows.
std::vector<bool> filled_columns(const Image8& mask);

}  // namespace emask::firmware::daemon::testing
