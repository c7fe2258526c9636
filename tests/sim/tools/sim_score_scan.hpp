// Scores a scanned panorama (a session the appliance wrote) against the
// simulated subject's cylindrical truth, with the comparison the daemon's
// HIL tests use (tests/firmware/daemon/support/panorama_compare.hpp).
#pragma once

#include <cstdint>
#include <string>

#include "emask/drivers/status.hpp"
#include "panorama_compare.hpp"

namespace emask::sim::tools {

struct ScanScoreInputs {
    std::string session_dir;  // panorama.png, panorama_mask.png (optional: all columns filled)
    std::string truth_dir;    // cylinder.json, cylinder_rgb.png, cylinder_range.png
    firmware::daemon::testing::SlitCamera camera;  // boards/sim/board.toml's by default
    int max_shift_columns = 64;
};

struct ScanScore {
    std::uint32_t columns = 0;         // the panorama's
    std::uint32_t filled_columns = 0;  // per its mask
    firmware::daemon::testing::PanoramaComparison comparison;
    double shift_deg = 0;          // shift_columns * 360 / columns
    double shift_mm_at_100mm = 0;  // that angle as an arc on a 100 mm radius (about the cheek)
};

// Errors: kNotFound / kProtocol naming the file that is missing or does
// not decode; kProtocol when no truth texel could be compared.
drivers::Expected<ScanScore> score_scan(const ScanScoreInputs& inputs);

// The slit camera of a board file's [calibration] (px_per_mm,
// camera_distance_mm, principal_y_px). Errors: kNotFound (no file),
// kInvalidArgument naming the key that is missing or not positive.
drivers::Expected<firmware::daemon::testing::SlitCamera> slit_camera_from_board(
    const std::string& board_toml);

}  // namespace emask::sim::tools
