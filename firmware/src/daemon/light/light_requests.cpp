#include "daemon/light/light_requests.hpp"

#include <utility>

namespace emask::firmware::daemon {

LightRequestQueue::LightRequestQueue(std::size_t apply_capacity)
    : slots_(apply_capacity < 1 ? 1 : apply_capacity) {
    // Reserved up front so that the control thread's pushes do not allocate
    // in the common case (a handful of all-offs before the worker runs).
    all_off_tickets_.reserve(8);
    discarded_.reserve(slots_.size());
}

bool LightRequestQueue::push_apply(std::uint64_t ticket, protocol::modbus::LightChannel channel,
                                   const protocol::modbus::ChannelSettings& settings) {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        if (closed_ || size_ == slots_.size()) return false;
        Apply& slot = slots_[(head_ + size_) % slots_.size()];
        slot.ticket = ticket;
        slot.channel = channel;
        slot.settings = settings;
        ++size_;
    }
    filled_.notify_one();
    return true;
}

void LightRequestQueue::push_all_off(std::uint64_t ticket) {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        for (std::size_t i = 0; i < size_; ++i)
            discarded_.push_back(slots_[(head_ + i) % slots_.size()].ticket);
        head_ = 0;
        size_ = 0;
        all_off_tickets_.push_back(ticket);
    }
    filled_.notify_one();
}

bool LightRequestQueue::pop_for(LightRequest& out, std::chrono::microseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    const auto ready = [this] { return closed_ || !all_off_tickets_.empty() || size_ > 0; };
    if (!filled_.wait_for(lock, timeout, ready) || closed_) return false;
    if (!all_off_tickets_.empty()) {
        out.kind = LightRequest::Kind::kAllOff;
        out.ticket = all_off_tickets_.front();
        // Swap, so the buffers circulate between the queue and the worker.
        out.all_off_tickets.clear();
        out.discarded.clear();
        std::swap(out.all_off_tickets, all_off_tickets_);
        std::swap(out.discarded, discarded_);
        return true;
    }
    const Apply& a = slots_[head_];
    out.kind = LightRequest::Kind::kApply;
    out.ticket = a.ticket;
    out.channel = a.channel;
    out.settings = a.settings;
    out.all_off_tickets.clear();
    out.discarded.clear();
    head_ = (head_ + 1) % slots_.size();
    --size_;
    return true;
}

void LightRequestQueue::close() {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        closed_ = true;
    }
    filled_.notify_all();
}

std::size_t LightRequestQueue::queued_applies() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return size_;
}

}  // namespace emask::firmware::daemon
