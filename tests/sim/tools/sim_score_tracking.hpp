// Scores a live tracking run against the simulated world's truth: the
// host's tracks.csv (what `emask track --live` measured) and its
// latency.csv (which camera frame each row is) against frames.jsonl (where
// every dot really was at each frame's mid-exposure). Used by
// emask-sim-score and ./scripts/demo (docs/demo.md).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "csv_table.hpp"
#include "emask/drivers/status.hpp"
#include "sim_truth.hpp"

namespace emask::sim::tools {

// One camera frame of the truth, with what the re-render needs too.
struct ScoredTruthFrame {
    firmware::daemon::testing::TruthFrame frame;
    double performance_time_s = 0;  // where in the recorded performance the face was
    double angle_rad = 0;           // true turntable angle at mid-exposure
};

// The truth frames keyed by their reported mid-exposure (µs, device
// CLOCK_MONOTONIC): unique across camera restarts, unlike the sequence
// number, which starts at 0 on every camera start.
using TruthByTime = std::map<std::int64_t, ScoredTruthFrame>;

// Reads truth_dir/frames.jsonl (a last line without its newline, still
// being written, is skipped). Errors: kNotFound (no file), kProtocol naming
// the line that does not parse.
drivers::Expected<TruthByTime> read_truth_by_time(const std::string& truth_dir);

// One row of latency.csv: the camera frame behind a tracks.csv frame.
struct LiveFrame {
    std::uint32_t frame_seq = 0;
    std::int64_t mid_exposure_us = 0;
};

// How a tracks.csv frame number names its camera frame, when latency.csv
// has no `frame` column of its own (which, when present, always wins).
enum class FrameKey : std::uint8_t {
    kRelative,  // frame = frame_seq − the first row's frame_seq (mod 2^32): emask track --live's stream frame
    kIndex,     // frame = row index of latency.csv (0, 1, 2, ... in arrival order)
    kSeq,       // frame = frame_seq
};

// Parses latency.csv (frame_seq,mid_exposure_us,... with a header) into
// frame number → camera frame. Errors: kProtocol naming the missing column
// or the line whose number does not parse.
drivers::Expected<std::map<int, LiveFrame>> read_live_frames(const std::string& latency_csv_text,
                                                             FrameKey key);

struct TrackSpot {
    int id = 0;
    double x_px = 0;
    double y_px = 0;
    std::string state;  // tracked, reacquired, lost, predicted
};

// tracks.csv (frame,id,x,y,state[,intensity]) grouped by frame number.
// Errors: kProtocol naming the missing column or the bad line.
drivers::Expected<std::map<int, std::vector<TrackSpot>>> read_track_spots(const std::string& tracks_csv_text);

struct TrackingScoreOptions {
    double match_radius_px = 3.0;  // a measured spot farther than this from every visible dot is unmatched
};

struct TrackingScore {
    std::size_t frames = 0;          // frames in tracks.csv
    std::size_t frames_matched = 0;  // found in the truth by their mid-exposure
    std::size_t seq_mismatches = 0;  // found, but the truth's sequence number differs
    std::size_t spots_measured = 0;  // tracked or reacquired spots in matched frames
    std::size_t spots_matched = 0;   // of those, within the radius of a visible true dot
    std::size_t visible_dots = 0;    // visible true dots in the matched frames
    std::size_t dots_covered = 0;    // visible true dots that are some matched spot's nearest
    double rms_px = 0;               // over the matched spots
    double median_px = 0;
    double p95_px = 0;
    double max_px = 0;
    double matched_fraction = 0;  // spots_matched / spots_measured
    double coverage = 0;          // dots_covered / visible_dots
};

// Each measured spot is paired with the nearest visible true dot of its
// frame (frames paired by mid-exposure through `frames`). Frames missing
// from `frames` or from the truth count as unmatched; they do not fail.
TrackingScore score_tracking(const std::map<int, std::vector<TrackSpot>>& tracks,
                             const std::map<int, LiveFrame>& frames, const TruthByTime& truth,
                             const TrackingScoreOptions& options);

// The p-quantile (0..1) of `values` by linear interpolation; 0 when empty.
double quantile(std::vector<double> values, double p);

}  // namespace emask::sim::tools
