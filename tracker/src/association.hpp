// Validation of a measurement against an id's history, and resolution of the
// case where two ids end on one spot.
#pragma once

#include <span>

#include "emask/tracker/tracker.hpp"
#include "track_state.hpp"

namespace emask::tracker::detail {

// Does measurement c (started from prediction (px, py)) belong to a spot with
// history st? Checks the SNR, the shift from the prediction, the integrated
// intensity against the running level and the width against the running
// width. max_shift_px bounds the shift (search radius when reacquiring).
bool validate(const CentroidResult& c, const TrackState& st, double px, double py, double max_shift_px,
              const TrackerConfig& config) noexcept;

// How well c matches the id: shift relative to the search radius plus the
// log-ratio of intensity to the running level. Lower is better.
double match_cost(const CentroidResult& c, const TrackState& st, double px, double py,
                  const TrackerConfig& config) noexcept;

// Two measurements closer than this are the same spot, px.
double same_spot_distance_px(double sigma_a_px, double sigma_b_px) noexcept;
// Two spots closer than this share light (flagged kMerged), px.
double merge_distance_px(double sigma_a_px, double sigma_b_px) noexcept;

// Result of a conflict between ids a and b on one spot.
struct ConflictOutcome {
    bool a_keeps = true;  // a keeps the spot, b loses it (else the reverse)
    bool merged = false;  // the spot holds the light of both: a genuine merge
};

// The better-matching id keeps the spot. It is a genuine merge (both flagged
// kMerged) when the spot's intensity covers most of both running levels.
ConflictOutcome resolve_conflict(const Measurement& a, const TrackState& sa, const Measurement& b,
                                 const TrackState& sb) noexcept;

}  // namespace emask::tracker::detail
