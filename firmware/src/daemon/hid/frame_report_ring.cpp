#include "daemon/hid/frame_report_ring.hpp"

#include <sys/eventfd.h>
#include <unistd.h>

#include "emask/protocol/hid/capacity.hpp"

namespace emask::firmware::daemon {

namespace hid = protocol::hid;

FrameReportRing::FrameReportRing(std::size_t capacity_reports, hid::ReportSize size)
    : capacity_(capacity_reports < 1 ? 1 : capacity_reports),
      size_(size),
      n_(hid::report_bytes(size)),
      bytes_(capacity_ * n_),
      meta_(capacity_),
      wake_(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {}

FrameReportRing::PostResult FrameReportRing::post(const hid::FrameHeader& header,
                                                  std::span<const hid::SpotRecord> spots,
                                                  drivers::MonotonicUs dequeued_us,
                                                  drivers::MonotonicUs tracked_us) noexcept {
    if (!hid::frame_fits(spots.size(), size_)) return PostResult::kOversized;
    const std::size_t parts = hid::reports_per_frame(spots.size(), size_);

    std::lock_guard<std::mutex> lock(producer_mutex_);
    const std::uint64_t write = written_.load(std::memory_order_relaxed);
    const std::uint64_t read = read_.load(std::memory_order_acquire);
    if (capacity_ - static_cast<std::size_t>(write - read) < parts) return PostResult::kFull;

    const FrameTimes times{header.frame_seq, header.timestamp_us, dequeued_us, tracked_us, 0};
    for (std::size_t p = 0; p < parts; ++p) {
        const std::size_t slot = static_cast<std::size_t>((write + p) % capacity_);
        const protocol::Result<hid::CentroidFrame> part = hid::make_frame_part(header, spots, p, size_);
        if (!part) return PostResult::kInvalid;
        const protocol::Result<std::size_t> encoded =
            hid::encode(*part, protocol::MutableByteSpan(bytes_.data() + slot * n_, n_));
        // Nothing is published until every part encoded, so a failure here
        // leaves the ring as it was.
        if (!encoded) return PostResult::kInvalid;
        meta_[slot] = Meta{p + 1 == parts, times};
    }
    written_.store(write + parts, std::memory_order_seq_cst);
    if (read_.load(std::memory_order_seq_cst) == write) {
        const std::uint64_t one = 1;
        [[maybe_unused]] const ssize_t n = ::write(wake_.get(), &one, sizeof one);
    }
    return PostResult::kQueued;
}

bool FrameReportRing::empty() const noexcept {
    return read_.load(std::memory_order_relaxed) == written_.load(std::memory_order_seq_cst);
}

std::size_t FrameReportRing::size() const noexcept {
    return static_cast<std::size_t>(written_.load(std::memory_order_seq_cst) -
                                    read_.load(std::memory_order_relaxed));
}

FrameReportRing::Slot FrameReportRing::front() const noexcept {
    const std::size_t slot = static_cast<std::size_t>(read_.load(std::memory_order_relaxed) % capacity_);
    return Slot{{bytes_.data() + slot * n_, n_}, meta_[slot].last_part, meta_[slot].times};
}

void FrameReportRing::pop_front() noexcept { read_.fetch_add(1, std::memory_order_seq_cst); }

void FrameReportRing::clear_wake() noexcept {
    std::uint64_t count = 0;
    [[maybe_unused]] const ssize_t n = ::read(wake_.get(), &count, sizeof count);
}

}  // namespace emask::firmware::daemon
