// frame_seq bookkeeping between complete CentroidFrames: how many frames went
// missing before each one. The camera's u32 counter wraps, so distances are
// taken modulo 2^32; a distance of 2^31 or more is the counter going
// backwards (a new tracking session, a restarted daemon), not a gap.
#pragma once

#include <cstdint>
#include <optional>

namespace emask::host::device {

class FrameSeqTracker {
public:
    // Records a complete frame and returns the frames skipped before it
    // (0 for the first frame, a repeat, or a restart of the counter).
    std::uint32_t complete(std::uint32_t frame_seq) noexcept {
        std::uint32_t skipped = 0;
        if (last_) {
            const std::uint32_t distance = frame_seq - *last_;  // modulo 2^32
            if (distance >= 2 && distance < kBackwards) skipped = distance - 1;
        }
        last_ = frame_seq;
        return skipped;
    }
    void reset() noexcept { last_.reset(); }

private:
    static constexpr std::uint32_t kBackwards = 1U << 31;
    std::optional<std::uint32_t> last_;
};

}  // namespace emask::host::device
