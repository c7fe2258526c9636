// FrameReportRing: the pre-encoded CentroidFrame reports between the frame
// path (producer) and the HID thread (the one consumer).
//
// The frame path encodes every part of a frame straight into slots allocated
// at construction, so posting a frame never allocates and never waits for
// the consumer: producers only share a mutex among themselves (normally one
// pipeline thread, so it is uncontended), and hand over through two atomic
// indices. A frame goes in whole or not at all, so the host never sees the
// first parts of a frame whose rest did not fit.
//
// The consumer sends a slot straight from the ring (front(), then
// pop_front()), so a report is copied exactly once, by the encoder.
//
// wait_fd() is an eventfd that becomes readable when a frame is posted into
// an empty ring; the consumer calls clear_wake() before it looks at the ring,
// so a frame posted after its last look always wakes it.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <span>
#include <vector>

#include "daemon/common/sinks.hpp"
#include "emask/drivers/clock.hpp"
#include "emask/drivers/unique_fd.hpp"
#include "emask/protocol/hid/centroid_frame.hpp"
#include "emask/protocol/hid/report.hpp"

namespace emask::firmware::daemon {

class FrameReportRing {
public:
    enum class PostResult : std::uint8_t {
        kQueued,
        kFull,       // fewer free slots than the frame has parts
        kOversized,  // more spots than one frame can carry at this N (max_spots_per_frame)
        kInvalid,    // a spot did not encode (state outside the enum, x/y outside the 24-bit range)
    };

    // One queued report and what the consumer needs to know about it.
    struct Slot {
        std::span<const std::uint8_t> report;  // N bytes, a CentroidFrame part
        bool last_part = false;                // the frame is complete once this one is written
        FrameTimes times;                      // written_us is left 0 for the consumer to fill
    };

    // capacity_reports >= 1 (0 is taken as 1). Allocates every slot and the eventfd.
    FrameReportRing(std::size_t capacity_reports, protocol::hid::ReportSize size);

    FrameReportRing(const FrameReportRing&) = delete;
    FrameReportRing& operator=(const FrameReportRing&) = delete;

    std::size_t capacity() const noexcept { return capacity_; }

    // Producers, any thread. Encodes every part (make_frame_part's canonical
    // split) or none.
    PostResult post(const protocol::hid::FrameHeader& header,
                    std::span<const protocol::hid::SpotRecord> spots, drivers::MonotonicUs dequeued_us,
                    drivers::MonotonicUs tracked_us) noexcept;

    // Consumer (one thread).
    bool empty() const noexcept;
    std::size_t size() const noexcept;
    Slot front() const noexcept;  // precondition: !empty()
    void pop_front() noexcept;    // precondition: !empty()
    void clear_wake() noexcept;
    int wait_fd() const noexcept { return wake_.get(); }

private:
    std::size_t capacity_;
    protocol::hid::ReportSize size_;
    std::size_t n_;
    std::vector<std::uint8_t> bytes_;  // capacity_ * n_
    struct Meta {
        bool last_part = false;
        FrameTimes times;
    };
    std::vector<Meta> meta_;

    std::mutex producer_mutex_;
    // Free-running counts of reports written and read; slot = count % capacity.
    // seq_cst on both sides: the producer's "was it empty?" check and the
    // consumer's "is it empty?" check cannot both miss each other.
    std::atomic<std::uint64_t> written_{0};
    std::atomic<std::uint64_t> read_{0};
    drivers::UniqueFd wake_;
};

}  // namespace emask::firmware::daemon
