#include "live/snapshot_buffer.hpp"

#include <utility>

namespace emask::host::live {

void copy_snapshot(const FeedSnapshot& from, FeedSnapshot& to) {
    to.version = from.version;
    to.frame_seq = from.frame_seq;
    to.mid_exposure_us = from.mid_exposure_us;
    to.warped_us = from.warped_us;
    to.camera_width_px = from.camera_width_px;
    to.camera_height_px = from.camera_height_px;
    to.spots = from.spots;
    to.mesh.layout = from.mesh.layout;
    to.mesh.position_mm = from.mesh.position_mm;
    to.mesh.normal = from.mesh.normal;
    to.mesh.uv = from.mesh.uv;
    if (to.mesh.triangles.size() != from.mesh.triangles.size()) to.mesh.triangles = from.mesh.triangles;
    to.stats = from.stats;
}

std::uint64_t SnapshotBuffer::publish() {
    const std::lock_guard<std::mutex> lock(swap_mutex_);
    slots_[back_].version = ++version_;
    std::swap(back_, middle_);
    fresh_ = true;
    return version_;
}

bool SnapshotBuffer::latest(FeedSnapshot& out) {
    const std::lock_guard<std::mutex> reader(reader_mutex_);
    {
        const std::lock_guard<std::mutex> lock(swap_mutex_);
        if (fresh_) {
            std::swap(front_, middle_);
            fresh_ = false;
        }
    }
    // front_ is the reader's own slot now: the producer never touches it.
    const FeedSnapshot& newest = slots_[front_];
    if (newest.version == 0 || newest.version <= out.version) return false;
    copy_snapshot(newest, out);
    return true;
}

void SnapshotBuffer::reserve_spots(std::size_t spots) {
    for (FeedSnapshot& s : slots_) s.spots.reserve(spots);
}

std::uint64_t SnapshotBuffer::version() const {
    const std::lock_guard<std::mutex> lock(swap_mutex_);
    return version_;
}

}  // namespace emask::host::live
