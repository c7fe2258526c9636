// A fixed-capacity FIFO of move-only work items (session jobs, host
// requests), used under the worker's inbox lock. Unlike BoundedQueue it takes
// items by move, so a panorama's pixels are handed over, never copied.
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

namespace emask::firmware::daemon {

template <typename T>
class FixedRing {
public:
    explicit FixedRing(std::size_t capacity) : slots_(capacity < 1 ? 1 : capacity) {}

    std::size_t capacity() const noexcept { return slots_.size(); }
    std::size_t size() const noexcept { return size_; }
    bool empty() const noexcept { return size_ == 0; }
    bool full() const noexcept { return size_ == slots_.size(); }

    // False (and `item` untouched) when full.
    bool try_push(T&& item) {
        if (full()) return false;
        slots_[(head_ + size_) % slots_.size()] = std::move(item);
        ++size_;
        return true;
    }
    // Precondition: !empty().
    const T& front() const noexcept { return slots_[head_]; }
    // Precondition: !empty(). The slot is reset so it holds no memory while idle.
    T take_front() {
        T out = std::move(slots_[head_]);
        slots_[head_] = T{};
        head_ = (head_ + 1) % slots_.size();
        --size_;
        return out;
    }

private:
    std::vector<T> slots_;
    std::size_t head_ = 0;
    std::size_t size_ = 0;
};

}  // namespace emask::firmware::daemon
