// Latest-wins hand-over of FeedSnapshots from one producer thread to one or
// more readers: a triple buffer. The producer fills its own back slot with no
// lock held, then swaps it with the middle slot under a lock held only for
// the swap; a reader swaps the middle slot with its front slot under the same
// lock and copies from the front slot into the caller's snapshot. So neither
// side ever waits for the other's copy, and a slow reader only skips versions.
// After every slot has seen the largest mesh and spot list, nothing allocates.
#pragma once

#include <array>
#include <cstdint>
#include <mutex>

#include "live/live_feed.hpp"

namespace emask::host::live {

// Copies `from` into `to` reusing to's buffers (vector assignment keeps the
// capacity it has); triangles only when their count differs (they are fixed
// after the first snapshot of a feed).
void copy_snapshot(const FeedSnapshot& from, FeedSnapshot& to);

class SnapshotBuffer {
public:
    // The producer's slot: fill it, then publish(). Only the producer thread
    // may touch it between publish() calls.
    FeedSnapshot& back() noexcept { return slots_[back_]; }
    // Hands the back slot over (its version is set to the next number) and
    // returns that version.
    std::uint64_t publish();
    // Copies the newest published snapshot into `out` if its version is newer
    // than out.version; false when nothing new. One reader at a time (a
    // mutex serialises readers).
    bool latest(FeedSnapshot& out);
    std::uint64_t version() const;
    // Reserves room for `spots` spots in every slot (call before the first
    // publish), so that spot lists up to that size never allocate.
    void reserve_spots(std::size_t spots);

private:
    std::array<FeedSnapshot, 3> slots_;
    int back_ = 0;
    int middle_ = 1;
    int front_ = 2;
    bool fresh_ = false;  // middle holds a version the readers have not taken yet
    std::uint64_t version_ = 0;
    mutable std::mutex swap_mutex_;  // guards middle_, fresh_, version_
    std::mutex reader_mutex_;        // one reader copies from front_ at a time
};

}  // namespace emask::host::live
