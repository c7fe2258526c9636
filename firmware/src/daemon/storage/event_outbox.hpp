// Where the worker thread posts StorageEvents for the control loop. The
// worker never waits for the control loop: a full queue drops the event,
// counts it and logs it (the session's state is still in the store).
#pragma once

#include <cstddef>

#include "daemon/common/bounded_queue.hpp"
#include "daemon/common/log.hpp"
#include "daemon/storage/storage_counters.hpp"
#include "daemon/storage/storage_worker.hpp"

namespace emask::firmware::daemon {

class EventOutbox {
public:
    EventOutbox(std::size_t capacity, StorageCounters& counters) : queue_(capacity), counters_(counters) {}

    void post(const StorageEvent& event) {
        if (queue_.try_push(event)) return;
        counters_.events_dropped.fetch_add(1, std::memory_order_relaxed);
        log_error("storage_event_dropped", {{"session", static_cast<unsigned long>(event.session_id)},
                                            {"kind", static_cast<int>(event.kind)},
                                            {"message", event.message}});
    }
    bool pop(StorageEvent& out) { return queue_.try_pop(out); }
    int wait_fd() const noexcept { return queue_.wait_fd(); }

private:
    BoundedQueue<StorageEvent> queue_;
    StorageCounters& counters_;
};

}  // namespace emask::firmware::daemon
