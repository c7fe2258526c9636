// A fixed-capacity FIFO shared between one producer thread (libcamera's
// requestCompleted callback) and one consumer (the frame loop). The lock is
// held for a copy of one element only, so the producer never waits on the
// consumer's work; a push into a full ring fails and is counted, never
// blocks. Storage is allocated by reset(), never per element.
#pragma once

#include <cstddef>
#include <cstdint>
#include <mutex>
#include <optional>
#include <vector>

namespace emask::drivers::camera_internal {

template <typename T>
class BoundedRing {
public:
    explicit BoundedRing(std::size_t capacity = 0) { reset(capacity); }

    // Drops the contents and sets a new capacity (not thread-safe against
    // concurrent push/pop: only while the producer is disconnected).
    void reset(std::size_t capacity) {
        std::lock_guard lock(mutex_);
        slots_.assign(capacity, T{});
        head_ = 0;
        count_ = 0;
        overflows_ = 0;
    }

    // False (and counted) when full.
    bool push(const T& value) noexcept {
        std::lock_guard lock(mutex_);
        if (count_ == slots_.size()) {
            ++overflows_;
            return false;
        }
        slots_[(head_ + count_) % slots_.size()] = value;
        ++count_;
        return true;
    }

    std::optional<T> pop() noexcept {
        std::lock_guard lock(mutex_);
        if (count_ == 0) return std::nullopt;
        T value = slots_[head_];
        head_ = (head_ + 1) % slots_.size();
        --count_;
        return value;
    }

    // Overflows since the last call.
    std::uint64_t take_overflows() noexcept {
        std::lock_guard lock(mutex_);
        const std::uint64_t n = overflows_;
        overflows_ = 0;
        return n;
    }

    std::size_t size() const noexcept {
        std::lock_guard lock(mutex_);
        return count_;
    }
    std::size_t capacity() const noexcept { return slots_.size(); }

private:
    mutable std::mutex mutex_;
    std::vector<T> slots_;
    std::size_t head_ = 0;
    std::size_t count_ = 0;
    std::uint64_t overflows_ = 0;
};

}  // namespace emask::drivers::camera_internal
