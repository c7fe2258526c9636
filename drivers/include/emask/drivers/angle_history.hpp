// AngleHistory: the turntable angle at any timestamp, for slit-scan.
//
// Each camera column is placed at the table's angle at that frame's
// mid-exposure, which falls between two position samples of the drive. The
// history keeps the last `capacity` samples (timestamp_us, position counts)
// in a ring allocated once at construction, unwraps them into one continuous
// count (across the drive's per-turn wrap, if it has one, and across the
// 32-bit counter wrap), and interpolates:
//   - kLinear: straight line between the two bracketing samples;
//   - kCubic: cubic Hermite between them, with each sample's slope taken from
//     the parabola through it and its neighbours (so no trust in the drive's
//     filtered velocity); exact for constant acceleration, closer than linear
//     on a rippled velocity, identical on a constant one.
// Queries a bounded time past the newest sample extrapolate along the last
// segment; later ones, ones before the oldest sample, and ones inside a gap
// of missing samples return an error instead of a guess.
//
// Unwrapping assumes the table moves less than half a counter period between
// two samples (half a turn for a per-turn counter: 18000 deg/s at a 10 ms
// SYNC), which a turntable with a person on it always does.
//
// Allocation-free after construction; not thread-safe (one thread owns it,
// the one that services the CAN bus; see turntable.hpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "emask/drivers/clock.hpp"

namespace emask::drivers {

enum class AngleInterpolation : std::uint8_t { kLinear, kCubic };

struct AngleHistoryConfig {
    std::size_t capacity = 4096;               // samples kept (40 s at a 10 ms SYNC)
    std::uint32_t counts_per_turn = 1U << 20;  // encoder counts per table turn (> 0)
    // The drive reports position modulo counts_per_turn (0 .. cpt-1) instead of
    // a free-running 32-bit count.
    bool position_wraps_per_turn = false;
    std::uint32_t max_extrapolation_us = 20'000;  // past the newest sample
    std::uint32_t max_gap_us = 50'000;            // bracketing samples further apart: kGap
    AngleInterpolation interpolation = AngleInterpolation::kLinear;
};

enum class AngleError : std::uint8_t {
    kOk = 0,
    kEmpty,   // no sample yet
    kTooOld,  // before the oldest sample kept
    kTooNew,  // more than max_extrapolation_us past the newest sample
    kGap,     // between two samples more than max_gap_us apart (samples were lost)
};

const char* to_string(AngleError error) noexcept;

struct AngleAt {
    AngleError error = AngleError::kEmpty;
    double angle_deg = 0;           // unwrapped: continuous beyond +-360
    double wrapped_deg = 0;         // the same angle in [0, 360)
    double velocity_deg_per_s = 0;  // slope of the interpolant at that time
    bool extrapolated = false;      // past the newest sample

    bool ok() const noexcept { return error == AngleError::kOk; }
};

struct AngleHistoryStats {
    std::uint64_t samples = 0;       // accepted
    std::uint64_t out_of_order = 0;  // rejected: timestamp not after the newest
    std::uint64_t overwritten = 0;   // the oldest dropped because the ring was full
};

class AngleHistory {
public:
    // Allocates the ring. A capacity below 2 is raised to 2; counts_per_turn 0 to 1.
    explicit AngleHistory(const AngleHistoryConfig& config);

    const AngleHistoryConfig& config() const noexcept { return config_; }

    // Adds the sample taken at `timestamp_us` with the drive's raw position.
    // Returns false (and counts it) when timestamp_us is not after the newest
    // sample; the sample is then ignored.
    bool push(MonotonicUs timestamp_us, std::int32_t raw_position_counts) noexcept;

    // The angle at `timestamp_us`; see AngleError for the failures.
    AngleAt at(MonotonicUs timestamp_us) const noexcept;

    // Forgets every sample (e.g. when homing moves the drive's zero). The next
    // sample starts the unwrapped count again from its raw value.
    void clear() noexcept;

    std::size_t size() const noexcept { return size_; }
    bool empty() const noexcept { return size_ == 0; }
    MonotonicUs oldest_us() const noexcept;  // precondition: !empty()
    MonotonicUs newest_us() const noexcept;  // precondition: !empty()
    // The newest position, unwrapped, in counts. Precondition: !empty().
    std::int64_t newest_counts() const noexcept;
    AngleHistoryStats stats() const noexcept { return stats_; }

    // Unwrapped counts -> degrees, and degrees -> [0, 360).
    double counts_to_deg(std::int64_t counts) const noexcept;
    static double wrap_deg(double deg) noexcept;

private:
    struct Sample {
        MonotonicUs t_us;
        std::int64_t counts;  // unwrapped
    };
    const Sample& sample(std::size_t i) const noexcept;  // 0 = oldest
    double slope(std::size_t i) const noexcept;          // counts/µs at sample i (kCubic, extrapolation)
    AngleAt make(double counts, double counts_per_us, bool extrapolated) const noexcept;

    AngleHistoryConfig config_;
    std::vector<Sample> ring_;
    std::size_t head_ = 0;  // index of the oldest
    std::size_t size_ = 0;
    std::int32_t last_raw_ = 0;
    AngleHistoryStats stats_;
};

}  // namespace emask::drivers
