// Renders the tracking scene of the simulated performance into files the
// host reads (docs/host-simtools.md): frames for `emask track`, its seeds,
// the per-dot truth and the warp map's landmark layout.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "emask/drivers/status.hpp"
#include "emask/sim/render.hpp"

namespace emask::sim::tools {

// The appliance's camera (tests/sim/app/sim_config.hpp): 1456 × 1088,
// 3.4 px/mm at the axis, 1000 mm away, principal point at the centre.
CameraModel appliance_camera();

// One frame to render at a given moment of the world: where the recorded
// performance was and how the turntable stood (from emask-sim's truth,
// frames.jsonl, for a live run's frames: docs/demo.md).
struct FrameTime {
    double performance_time_s = 0;
    double turntable_angle_rad = 0;
};

struct PerformanceOptions {
    std::string out_dir;
    // When not empty, frame i is rendered at times[i] (frames, fps and
    // start_s are then unused).
    std::vector<FrameTime> times;
    int frames = 60;
    double fps = 30.0;
    double start_s = 0.0;  // performance time of frame 0
    CameraModel camera = appliance_camera();
    std::uint32_t exposure_us = 1000;  // coaxial light fully on over the exposure
    float analogue_gain = 1.0F;        // multiplier
    bool photo = false;                // also DIR/photo/photo_NNNNN.png, RGB under the photo light
    std::uint32_t photo_exposure_us = 4000;
    SubjectOptions subject;
};

struct PerformanceSummary {
    int frames = 0;
    std::size_t seeds = 0;  // visible dots in frame 0
    std::size_t landmarks = 0;
    std::vector<std::string> missing_landmarks;
};

// Writes into options.out_dir (created):
//   frame_00000.png ...  mono8, the tracking camera's view
//   init.csv             id,x,y of the dots visible in frame 0 (their truth)
//   truth.csv            frame,id,x,y,visible for every frame and dot
//   landmarks.toml       [layout] with [[layout.landmark]] name, image_px, model
//   photo/photo_00000.png ... with options.photo
// Errors: the subject's (naming its file), kInvalidArgument for a bad frame
// count or rate, kIo naming the file that could not be written.
drivers::Expected<PerformanceSummary> write_performance(const PerformanceOptions& options);

// Reads a times file: a CSV with a header naming performance_time_s and
// (optionally) angle_rad, one row per frame in order; other columns are
// ignored (emask-sim-score performer writes one). Errors: kNotFound (no
// file), kInvalidArgument naming the line or the missing column.
drivers::Expected<std::vector<FrameTime>> read_frame_times(const std::string& path);

}  // namespace emask::sim::tools
