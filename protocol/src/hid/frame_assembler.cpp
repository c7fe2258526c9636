#include "emask/protocol/hid/frame_assembler.hpp"

#include <algorithm>

namespace emask::protocol::hid {

void FrameAssembler::abandon_current() noexcept {
    if (in_progress_) ++frames_incomplete_;
    in_progress_ = false;
    stored_ = 0;
}

bool FrameAssembler::continues_current(const CentroidFrame& part) const noexcept {
    return in_progress_ && part.part_index == next_part_ && part.part_count == part_count_ &&
           part.total_spots == total_spots_ && part.frame == header_;
}

FrameAssembler::Outcome FrameAssembler::accept(const CentroidFrame& part) noexcept {
    if (part.part_index == 0) {
        abandon_current();  // a new frame starts; an unfinished one lost its tail
        if (part.total_spots > storage_.size()) {
            ++frames_overflowed_;
            return Outcome::kDropped;
        }
        header_ = part.frame;
        part_count_ = part.part_count;
        total_spots_ = part.total_spots;
        next_part_ = 0;
        in_progress_ = true;
    } else if (!continues_current(part)) {
        abandon_current();  // a part in between went missing
        ++parts_orphaned_;
        return Outcome::kDropped;
    }

    // Decoded parts follow the canonical split, but a hand-made part might
    // not: never write past the frame's total.
    if (stored_ + part.spot_count > total_spots_) {
        abandon_current();
        return Outcome::kDropped;
    }
    std::copy_n(part.spots.begin(), part.spot_count, storage_.begin() + static_cast<std::ptrdiff_t>(stored_));
    stored_ += part.spot_count;
    ++next_part_;

    if (next_part_ < part_count_) return Outcome::kPartStored;
    in_progress_ = false;
    if (stored_ != total_spots_) {
        ++frames_incomplete_;
        stored_ = 0;
        return Outcome::kDropped;
    }
    ++frames_complete_;
    return Outcome::kFrameComplete;
}

}  // namespace emask::protocol::hid
