// The inputs `emask render --side-by-side` needs to show a live run: the
// live stream carries only centroids, so the performer's camera frames are
// re-rendered from the world's truth (performance time and turntable angle
// of each streamed frame) by `emask-sim-performance --times`. The
// side-by-side pairs performer frame i (its i-th file) with tracks.csv frame i
// and the render named frame_0000i.png, so the frames that have a warped
// render are renumbered 0..M-1 in all three.
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "emask/drivers/status.hpp"
#include "sim_score_tracking.hpp"

namespace emask::sim::tools {

// Writes into out_dir (created):
//   times.csv   frame,performance_time_s,angle_rad,frame_seq,mid_exposure_us
//   tracks.csv  the selected frames' spots, frame renumbered 0..M-1
//   warped/frame_NNNNN.png  symbolic links to the renders, renumbered alike
// for the tracks.csv frames that have a render warped_dir/frame_NNNNN.png
// (NNNNN = the tracks.csv frame) and a truth frame; at most max_frames of
// them (0: all), evenly spread. Returns how many. Errors: kNotFound when no
// frame qualifies (naming warped_dir), kIo naming what could not be written.
drivers::Expected<std::size_t> write_performer_inputs(const std::map<int, std::vector<TrackSpot>>& tracks,
                                                      const std::map<int, LiveFrame>& frames,
                                                      const TruthByTime& truth, const std::string& warped_dir,
                                                      const std::string& out_dir, int max_frames);

}  // namespace emask::sim::tools
