// Host-side reassembly of CentroidFrame parts into whole frames, with
// detection of missing parts. The device sends the parts of one frame in
// order and back to back (other report types may come in between), so a part
// out of order means a report was lost.
//
// No allocation: the caller provides the spot storage.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "emask/protocol/hid/centroid_frame.hpp"

namespace emask::protocol::hid {

class FrameAssembler {
public:
    enum class Outcome : std::uint8_t {
        kPartStored,     // a part of a frame still in progress
        kFrameComplete,  // header() and spots() hold a whole frame
        kDropped,        // this part cannot be used (see the counters)
    };

    // `storage` must outlive the assembler; frames with more spots than
    // storage.size() are dropped and counted as overflow.
    explicit FrameAssembler(std::span<SpotRecord> storage) noexcept : storage_(storage) {}

    // Feeds one decoded part. If a frame was in progress and this part does
    // not continue it, the unfinished frame is counted in frames_incomplete().
    Outcome accept(const CentroidFrame& part) noexcept;

    // Valid after kFrameComplete until the next accept().
    const FrameHeader& header() const noexcept { return header_; }
    std::span<const SpotRecord> spots() const noexcept { return storage_.first(stored_); }

    std::uint64_t frames_complete() const noexcept { return frames_complete_; }
    std::uint64_t frames_incomplete() const noexcept { return frames_incomplete_; }  // a part went missing
    std::uint64_t frames_overflowed() const noexcept { return frames_overflowed_; }  // storage too small
    std::uint64_t parts_orphaned() const noexcept {
        return parts_orphaned_;
    }  // part of a frame whose start was missed

private:
    void abandon_current() noexcept;
    bool continues_current(const CentroidFrame& part) const noexcept;

    std::span<SpotRecord> storage_;
    FrameHeader header_{};
    bool in_progress_ = false;
    std::uint8_t next_part_ = 0;
    std::uint8_t part_count_ = 0;
    std::uint16_t total_spots_ = 0;
    std::size_t stored_ = 0;
    std::uint64_t frames_complete_ = 0;
    std::uint64_t frames_incomplete_ = 0;
    std::uint64_t frames_overflowed_ = 0;
    std::uint64_t parts_orphaned_ = 0;
};

}  // namespace emask::protocol::hid
