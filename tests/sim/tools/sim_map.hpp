// The warp map for the simulated appliance (docs/host-live.md, "The map for
// the simulated camera"): an automatic [layout] whose landmarks are the
// subject's facial features (face_landmarks.hpp) projected through the
// appliance's tracking camera at the tracking pose (turntable at angle 0:
// the sim homes there, the face looks at the camera), with model
// coordinates on the head model emask-sim-head writes.
#pragma once

#include <string>

#include "emask/drivers/status.hpp"
#include "emask/sim/render.hpp"
#include "warp/map_file.hpp"

namespace emask::sim::tools {

struct SimMapOptions {
    std::string data_dir;     // subject folder ("" = the procedural head)
    std::string performance;  // recording in it ("" = the default)
    CameraModel camera;       // default: appliance_camera() (boards/sim/board.toml [calibration])
    double fps = 60;          // the live rate (the lost-spot time constants are in seconds anyway)
    host::warp::LayoutFit fit = host::warp::LayoutFit::kSimilarity;
};

// The map (landmarks at the subject's neutral pose: the performance moves
// them by a few mm, well inside what the similarity fit absorbs). Errors:
// the subject does not load; fewer landmarks than the fit needs.
drivers::Expected<host::warp::WarpMap> sim_map(const SimMapOptions& options);

}  // namespace emask::sim::tools
