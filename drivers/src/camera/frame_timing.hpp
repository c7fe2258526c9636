// Pure helpers every camera backend uses to fill FrameMeta: the mid-exposure
// time from whatever the device stamped, and drop counting from sequence
// numbers. No I/O; unit-tested in tests/drivers/camera/.
#pragma once

#include <cstdint>

#include "emask/drivers/camera.hpp"
#include "emask/drivers/clock.hpp"

namespace emask::drivers::camera_internal {

struct StampedExposure {
    MonotonicUs timestamp_us = 0;  // the device's timestamp, on CLOCK_MONOTONIC
    TimestampSource source = TimestampSource::kEndOfFrame;
    std::uint32_t exposure_us = 0;  // 0: unknown (no correction for it)
    std::uint32_t readout_us = 0;   // 0: unknown (no correction for it)
};

// The middle of the first row's exposure:
//   start of exposure:        ts + exposure/2
//   end of frame / received:  ts - readout - exposure/2   (clamped at 0)
// A receive time is later than the end of frame, so the result is an upper
// bound there. Rolling shutter: the frame's centre row is readout/2 later.
MonotonicUs mid_exposure_us(const StampedExposure& stamp) noexcept;

// Turns a device's 32-bit frame counter into a 64-bit sequence and the
// number of frames lost before each one.
//  - The first frame after reset() counts no drops: drivers differ in
//    whether their counter restarts at 0 on stream start, so inventing drops
//    there would be a lie.
//  - Every frame gets a sequence above the previous one: each dequeued
//    buffer is a new capture. A counter that repeats its previous number
//    (vivid restarts its count at 0 when its thread resynchronises, seen
//    under load in the kernel tier) or jumps backwards (a driver restart) is
//    resynchronised and counted in resyncs(), not as drops.
class SequenceTracker {
public:
    struct Step {
        std::uint64_t sequence = 0;
        std::uint32_t dropped_before = 0;
    };

    void reset() noexcept { started_ = false; }
    Step next(std::uint32_t raw) noexcept;
    std::uint64_t resyncs() const noexcept { return resyncs_; }

private:
    bool started_ = false;
    std::uint32_t last_raw_ = 0;
    std::uint64_t sequence_ = 0;
    std::uint64_t resyncs_ = 0;
};

}  // namespace emask::drivers::camera_internal
