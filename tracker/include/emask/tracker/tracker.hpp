// The spot tracker: Williams' iterated, intensity-weighted first moment,
// with automatic detection and stable ids across frames.
//
// Real-time contract: all memory is reserved by the constructor (sized by
// TrackerConfig::max_spots and the largest frame passed to reserve()); track()
// and detect_and_seed() allocate nothing, take no locks and do no I/O.
//
// Coordinates are pixels with (0,0) at the centre of the top-left pixel
// (see image_view.hpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include "emask/tracker/image_view.hpp"

namespace emask::tracker {

enum class SpotState : std::uint8_t {
    kTracked = 0,     // measured this frame and validated
    kLost = 1,        // not found this frame; position is the last known one
    kReacquired = 2,  // found again this frame after being lost; same id
};

const char* to_string(SpotState state) noexcept;  // "tracked", "lost", "reacquired"

// Bit flags in Spot::flags.
namespace spot_flags {
inline constexpr std::uint8_t kMerged = 0x01;    // shares its light with another spot this frame
inline constexpr std::uint8_t kNearEdge = 0x02;  // window clipped by the frame border
}  // namespace spot_flags

struct Seed {
    std::uint16_t id;
    double x_px;
    double y_px;
};

struct Spot {
    std::uint16_t id = 0;
    SpotState state = SpotState::kLost;
    std::uint8_t flags = 0;
    double x_px = 0;  // centroid; when lost, the last known position (never invented)
    double y_px = 0;
    double intensity = 0;           // background-subtracted integrated intensity, DN (0 when lost)
    double background = 0;          // local background level, DN per pixel
    double size_px = 0;             // RMS radius from the second moments, px
    double roundness = 0;           // minor/major RMS axis ratio in [0,1]; 1 = round
    std::uint8_t iterations = 0;    // centroid iterations used this frame
    std::uint32_t frames_lost = 0;  // consecutive frames lost (0 when found)
    // Extensions (appended so that existing aggregate initialisers still compile).
    double snr = 0;                 // matched-filter signal-to-noise ratio of this measurement (0 when lost)
    std::uint32_t frames_seen = 0;  // frames this spot was found in, in total
};

struct TrackerConfig {
    std::size_t max_spots = 256;
    // Centroid window half-size in px; 0 = adapt to each spot's measured size.
    int window_radius_px = 0;
    int min_window_radius_px = 2;
    int max_window_radius_px = 24;
    // Iterate the first moment until the shift is below epsilon or K passes.
    double epsilon_px = 0.01;
    int max_iterations = 10;
    // Tracking: constant-velocity prediction and search around it.
    double search_radius_px = 12.0;
    double max_shift_px = 20.0;  // a larger jump from the prediction is rejected
    // Validation of a measurement against the spot's running level.
    double min_intensity_ratio = 0.35;
    double max_intensity_ratio = 3.0;
    // Lost spots are re-acquired within this radius of the last/predicted position.
    double reacquire_radius_px = 16.0;
    // Detection (full frame).
    double detect_threshold_sigma = 6.0;  // above the background, in noise sigmas
    int min_area_px = 3;
    int max_area_px = 2500;
    double min_roundness = 0.4;

    // Extensions (appended; defaults keep the behaviour documented in docs/tracker.md).
    // Gaussian weight width relative to the spot's measured (pixel-integrated)
    // RMS width; 1 = matched filter. See docs/tracker.md for the efficiency study.
    double weight_sigma_factor = 1.25;
    double min_weight_sigma_px = 0.8;    // the weight never gets narrower than this, px
    double initial_spot_sigma_px = 1.5;  // assumed RMS width of a spot not yet measured, px
    // A measurement must reach this matched-filter SNR to count as found.
    double min_snr = 5.0;
    // Shape validation against the running size (ratio of RMS widths).
    double max_size_ratio = 2.0;
    // Correct the pixel-phase S-curve of small spots (see docs/tracker.md).
    bool correct_pixel_phase = true;
    // Detection: a component with more than this fraction of its light in one
    // pixel is a hot pixel or a glint, not a spot.
    double max_peak_fraction = 0.5;
    // Detection tile size for the background/noise map, px.
    int detect_tile_px = 128;
};

enum class TrackerError : std::uint8_t {
    kNone = 0,
    kTooManySeeds,   // more seeds than max_spots
    kDuplicateId,    // two seeds share an id
    kBadCoordinate,  // non-finite coordinate, or outside the frame given to check_seeds
    kFrameTooLarge,  // frame larger than reserved (see reserve())
};

const char* to_string(TrackerError error) noexcept;

// Check operator seeds without changing any tracker: kTooManySeeds is never
// returned here; kDuplicateId for a repeated id; kBadCoordinate for a
// non-finite coordinate or one outside [-0.5, width-0.5) x [-0.5, height-0.5).
// bad_index (if given) receives the index of the first offending seed.
TrackerError check_seeds(std::span<const Seed> seeds, int width, int height,
                         std::size_t* bad_index = nullptr) noexcept;

// Statistics of the last detect_and_seed() call (for logs and tests).
struct DetectionStats {
    std::size_t components = 0;         // connected components above the threshold
    std::size_t rejected_area = 0;      // too small (hot pixels) or too large
    std::size_t rejected_shape = 0;     // not round enough (irregular glints)
    std::size_t rejected_peak = 0;      // too much light in one pixel (hot pixels, glints)
    std::size_t rejected_centroid = 0;  // centroid did not converge or duplicated another
    std::size_t accepted = 0;           // candidates that passed every test
    std::size_t overflow_runs = 0;      // run-length buffer overflowed: counted, never silent
    double background_dn = 0;           // median of the tile backgrounds
    double noise_dn = 0;                // median of the tile noise sigmas
};

class Tracker {
public:
    explicit Tracker(const TrackerConfig& config = {});
    ~Tracker();
    Tracker(const Tracker&) = delete;
    Tracker& operator=(const Tracker&) = delete;
    Tracker(Tracker&&) noexcept;
    Tracker& operator=(Tracker&&) noexcept;

    // Reserve scratch space for frames up to width x height (detection needs
    // per-frame scratch). Call before the real-time loop; allocates.
    void reserve(int max_width, int max_height);

    // Replace the tracked set by operator-given seeds (approximate, within a
    // few px of the spot). They are refined on the next track() call.
    // On error nothing changes; bad_index (if given) receives the offending seed.
    TrackerError set_seeds(std::span<const Seed> seeds, std::size_t* bad_index = nullptr);

    // Detect spots over the whole frame and seed them with ids 0..n-1 in
    // raster order of their centroids (row-major: the row of the centroid's
    // nearest pixel, then x). Returns the number seeded (at most max_spots;
    // the brightest are kept). Replaces the tracked set, also when nothing is
    // found. A frame larger than reserve() was told grows the scratch
    // (allocates) rather than failing: call reserve() first in real time.
    // detection_stats() tells what was rejected and why.
    std::size_t detect_and_seed(Gray8View frame);
    std::size_t detect_and_seed(Gray16View frame);

    // Track one frame. The returned view stays valid until the next call.
    // Spot order is stable: the seed order. Empty or black frames mark every
    // spot lost.
    std::span<const Spot> track(Gray8View frame);
    std::span<const Spot> track(Gray16View frame);

    std::span<const Spot> spots() const noexcept;
    const TrackerConfig& config() const noexcept;

    // What the last detect_and_seed() found and rejected.
    const DetectionStats& detection_stats() const noexcept;

    // Same as the free function check_seeds().
    static TrackerError check_seeds(std::span<const Seed> seeds, int width, int height,
                                    std::size_t* bad_index = nullptr) noexcept;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace emask::tracker
