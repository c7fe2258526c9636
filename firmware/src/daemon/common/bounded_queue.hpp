// BoundedQueue<T>: the fixed-capacity hand-over between emaskd's threads
// (docs/firmware.md "Threads"). The real-time frame loop only ever calls
// try_push(), which never waits for I/O or for the consumer: when the queue is
// full the item is refused and counted, never silently lost. The storage
// thread may use push_for(), which waits (bounded) for room.
//
// Every slot is constructed once, at construction; push/pop copy- or
// move-assign into existing slots, so a T whose assignment reuses its
// capacity (std::array, a std::string assigned within its reserve) makes the
// queue allocation-free after start-up. The lock is held only for that
// assignment.
//
// wait_fd() is an eventfd that is readable while the queue is not empty, for
// the consumer's poll loop.
#pragma once

#include <sys/eventfd.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <utility>
#include <vector>

#include "emask/drivers/unique_fd.hpp"

namespace emask::firmware::daemon {

struct QueueStats {
    std::uint64_t pushed = 0;
    std::uint64_t popped = 0;
    std::uint64_t refused_full = 0;  // try_push/push_for found no room: the item was not queued
    std::size_t high_water = 0;      // most items queued at once
};

template <typename T>
class BoundedQueue {
public:
    // capacity >= 1. Allocates every slot and the eventfd.
    explicit BoundedQueue(std::size_t capacity)
        : slots_(capacity < 1 ? 1 : capacity), event_(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {}

    BoundedQueue(const BoundedQueue&) = delete;
    BoundedQueue& operator=(const BoundedQueue&) = delete;

    std::size_t capacity() const noexcept { return slots_.size(); }

    // Queues a copy of `item` unless the queue is full (then false, counted
    // in refused_full). Never waits except for the lock.
    bool try_push(const T& item) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (size_ == slots_.size()) {
            ++stats_.refused_full;
            return false;
        }
        slots_[(head_ + size_) % slots_.size()] = item;
        after_push();
        return true;
    }

    // As try_push, but waits up to `timeout` for room. For non-real-time
    // producers only (the storage thread sending blob chunks).
    bool push_for(const T& item, std::chrono::milliseconds timeout) {
        std::unique_lock<std::mutex> lock(mutex_);
        if (!room_.wait_for(lock, timeout, [this] { return size_ < slots_.size() || closed_; }) || closed_) {
            ++stats_.refused_full;
            return false;
        }
        slots_[(head_ + size_) % slots_.size()] = item;
        after_push();
        return true;
    }

    // Moves the oldest item into `out`. False when empty.
    bool try_pop(T& out) {
        std::lock_guard<std::mutex> lock(mutex_);
        return pop_locked(out);
    }

    // As try_pop, waiting up to `timeout` for an item.
    bool pop_for(T& out, std::chrono::milliseconds timeout) {
        std::unique_lock<std::mutex> lock(mutex_);
        if (!filled_.wait_for(lock, timeout, [this] { return size_ > 0 || closed_; })) return false;
        return pop_locked(out);
    }

    // Wakes every waiter; push_for() then fails at once. Items already queued
    // can still be popped.
    void close() {
        {
            std::lock_guard<std::mutex> lock(mutex_);
            closed_ = true;
        }
        room_.notify_all();
        filled_.notify_all();
    }

    std::size_t size() const {
        std::lock_guard<std::mutex> lock(mutex_);
        return size_;
    }
    QueueStats stats() const {
        std::lock_guard<std::mutex> lock(mutex_);
        return stats_;
    }
    // Readable while items are queued (level-triggered through the counter).
    int wait_fd() const noexcept { return event_.get(); }

private:
    void after_push() {
        ++size_;
        ++stats_.pushed;
        if (size_ > stats_.high_water) stats_.high_water = size_;
        if (size_ == 1) {
            const std::uint64_t one = 1;
            [[maybe_unused]] const ssize_t n = ::write(event_.get(), &one, sizeof one);
        }
        filled_.notify_one();
    }
    bool pop_locked(T& out) {
        if (size_ == 0) return false;
        // Swap rather than move, so the consumer's old buffer goes back into
        // the slot and capacities circulate instead of being reallocated.
        using std::swap;
        swap(out, slots_[head_]);
        head_ = (head_ + 1) % slots_.size();
        --size_;
        ++stats_.popped;
        if (size_ == 0) {
            std::uint64_t count = 0;
            [[maybe_unused]] const ssize_t n = ::read(event_.get(), &count, sizeof count);
        }
        room_.notify_one();
        return true;
    }

    mutable std::mutex mutex_;
    std::condition_variable room_;
    std::condition_variable filled_;
    std::vector<T> slots_;
    std::size_t head_ = 0;
    std::size_t size_ = 0;
    bool closed_ = false;
    QueueStats stats_{};
    drivers::UniqueFd event_;
};

}  // namespace emask::firmware::daemon
