// Per-id tracking state kept between frames.
#pragma once

#include "centroid.hpp"
#include "emask/tracker/tracker.hpp"

namespace emask::tracker::detail {

struct TrackState {
    double vx_px = 0, vy_px = 0;  // constant-velocity model, px per frame
    double level = 0;             // running integrated intensity, DN; 0 = not known yet
    double sigma_px = 0;          // running RMS width per axis, px; 0 = not known yet
    double noise_dn = 0;          // running background noise RMS at the spot, DN; 0 = not known yet
    PlaneBackground background;   // running local background plane (valid once fitted)
    bool pending = true;          // seeded, never measured yet
    bool found_last = false;      // found in the previous frame (velocity is meaningful)
};

// One frame's measurement of one id, before conflicts are resolved.
struct Measurement {
    bool found = false;
    bool from_search = false;  // came from a peak search rather than the prediction
    double pred_x_px = 0, pred_y_px = 0;
    double cost = 0;  // lower is a better match of the id's prediction and running level
    CentroidResult c;
};

}  // namespace emask::tracker::detail
