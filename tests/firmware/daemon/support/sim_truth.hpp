// The simulated world's ground truth, as emask-sim writes it into its truth
// folder (docs/simulation.md "Ground truth", docs/sim/camera.md "Truth
// file"): one line per camera frame in frames.jsonl, and the subject's
// cylindrical texture and range (cylinder_rgb.png, cylinder_range.png,
// cylinder.json).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "emask/drivers/clock.hpp"
#include "emask/drivers/status.hpp"

namespace emask::firmware::daemon::testing {

struct TruthDot {
    int id = 0;
    double x_px = 0;  // true projected centre; (0, 0) = centre of the top-left pixel
    double y_px = 0;
    bool visible = false;
    double peak_dn = 0;
};

struct TruthFrame {
    std::uint64_t seq = 0;                              // camera sequence number (0 at each camera start)
    std::string fate;                                   // delivered, drop-fault, no-buffer, late
    drivers::MonotonicUs mid_exposure_us = 0;           // true
    drivers::MonotonicUs reported_mid_exposure_us = 0;  // what the driver sees (= true without jitter)
    std::uint32_t exposure_us = 0;
    double angle_deg = 0;  // true turntable angle at mid-exposure, unwrapped
    std::string scene;     // scan, tracking
    double coax = 0, photo = 0, line = 0;
    std::vector<TruthDot> dots;

    bool delivered() const noexcept { return fate == "delivered"; }
};

// Reads truth_dir/frames.jsonl, keeping the frames whose true mid-exposure
// is at or after `from_us` (the file grows for as long as the camera runs).
// A last line without its newline (being written) is skipped. Errors:
// kNotFound (no file), kProtocol naming the line that does not parse.
drivers::Expected<std::vector<TruthFrame>> read_truth_frames(const std::string& truth_dir,
                                                             drivers::MonotonicUs from_us = 0);

// One line of frames.jsonl. Errors: kProtocol naming the key.
drivers::Expected<TruthFrame> parse_truth_frame(const std::string& json_line);

struct CylinderTruth {
    std::uint32_t columns = 0;  // column c at subject angle theta = c * 360 / columns deg
    std::uint32_t rows = 0;     // row r at height y_top_mm - r * y_step_mm
    double y_top_mm = 0;
    double y_step_mm = 0;
    double range_quantum_mm = 0.01;
    std::vector<std::uint8_t> rgb;  // rows x columns x 3
    std::vector<float> radius_mm;   // rows x columns, 0 where the ray from the axis meets nothing
};

// Reads cylinder.json, cylinder_rgb.png and cylinder_range.png. Errors:
// kNotFound / kProtocol naming the file (missing, undecodable, sizes that
// disagree with cylinder.json).
drivers::Expected<CylinderTruth> read_cylinder_truth(const std::string& truth_dir);

}  // namespace emask::firmware::daemon::testing
