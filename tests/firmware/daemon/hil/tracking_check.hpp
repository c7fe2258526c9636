// Streamed tracking frames against the simulated world's dot truth and
// against the session's recorded tracks.csv (shared by the tracking, fault
// and memory tests).
#pragma once

#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include "csv_table.hpp"
#include "device_client.hpp"
#include "sim_truth.hpp"

namespace emask::firmware::daemon::testing {

struct TrackingAccuracy {
    std::size_t frames = 0;             // streamed frames
    std::size_t frames_matched = 0;     // with a truth line at the same mid-exposure
    std::size_t seq_mismatches = 0;     // matched, but frame_seq != truth seq mod 2^32
    std::size_t visible_dots = 0;       // visible truth dots in matched frames
    std::size_t dots_matched = 0;       // of those, a measured spot within 2 px
    std::size_t tracked_dot_ids = 0;    // truth dots some track followed
    std::size_t untracked_dot_ids = 0;  // truth dots visible at times but never matched (not seeded)
    std::size_t tracked_visible = 0;    // visible_dots and dots_matched restricted to the tracked dots
    std::size_t tracked_matched = 0;
    double median_error_px = 0;
    double p95_error_px = 0;
    std::size_t blinks = 0;                // a truth dot invisible for >= 2 frames, visible before and after
    std::size_t blinks_reported_lost = 0;  // its track reported lost/predicted during the blink
    std::size_t blinks_reacquired = 0;     // and the same id measured on the dot again within 30 frames
    std::size_t blinks_new_id = 0;         // the dot measured again after the blink, but under another id
    std::string blink_detail;
};

TrackingAccuracy check_against_truth(const std::vector<AssembledFrame>& frames,
                                     const std::vector<TruthFrame>& truth);

struct RecordedTracks {
    std::set<std::uint64_t> frame_seqs;          // every frame_seq in the CSV
    std::vector<std::uint64_t> mid_exposure_us;  // one per frame, in file order
    std::size_t rows = 0;
    std::size_t streamed_frames_missing = 0;  // streamed with spots, absent from the CSV
    std::size_t spot_mismatches = 0;          // present, but a spot's state or position differs
    std::string first_problem;
};

// Parses tracks.csv and compares it with the streamed frames. Errors:
// kProtocol when the CSV lacks a needed column or a number does not parse.
drivers::Expected<RecordedTracks> check_recorded_tracks(const std::string& csv,
                                                        const std::vector<AssembledFrame>& streamed);

}  // namespace emask::firmware::daemon::testing
