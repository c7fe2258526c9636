// The head model's range from the simulated world's truth, laid out so that
// a panorama the appliance scanned textures it in register: the demo's
// "range from the world's truth file" (docs/demo.md).
//
// head_model.hpp maps texel row y to Y = y_top − y · rows · y_step / height,
// while the slit camera saw, in panorama row y, the surface at
// Y = (cy − y) · (D − R) / f. With R the head's typical radius R_ref the two
// agree for every row when y_top = cy · s and y_step = s · height / rows,
// s = (D − R_ref) / f. A point at radius R ≠ R_ref is then off by
// Y · (R − R_ref) / (D − R_ref) in the texture (about 3 mm at Y = 100 mm,
// R − R_ref = 30 mm), the parallax of a camera 1 m away.
#pragma once

#include <string>

#include "emask/drivers/status.hpp"
#include "panorama_compare.hpp"
#include "sim_truth.hpp"

namespace emask::sim::tools {

struct TruthModelOptions {
    int columns = 512;
    int rows = 272;
    int panorama_rows = 1088;                      // the camera's rows (the panorama's height)
    double reference_radius_mm = 0;                // R_ref; 0: the median radius of the band |Y| < 60 mm
    firmware::daemon::testing::SlitCamera camera;  // focal_px, cy_px, distance_mm
};

struct TruthModel {
    int columns = 0;
    int rows = 0;
    double y_top_mm = 0;
    double y_step_mm = 0;
    double reference_radius_mm = 0;
    double valid_fraction = 0;
    std::vector<float> radius_mm;  // rows × columns, 0 = void
};

// Resamples the truth's R(θ, Y) (bilinear over valid samples; void where
// less than half the weight is valid) onto the grid above. Errors:
// kInvalidArgument naming the option out of range, or when the truth has no
// valid radius to take R_ref from.
drivers::Expected<TruthModel> truth_model(const firmware::daemon::testing::CylinderTruth& truth,
                                          const TruthModelOptions& options);

// Writes DIR/range.png (16-bit, 0.01 mm per unit, 0 = void) and
// DIR/range.png.json (the emask-range-image sidecar, docs/host-io.md), a
// model directory that `emask model` reads. Errors: kIo naming the file.
drivers::Status write_model_directory(const TruthModel& model, const std::string& dir);

}  // namespace emask::sim::tools
