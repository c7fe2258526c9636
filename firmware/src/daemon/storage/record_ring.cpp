#include "daemon/storage/record_ring.hpp"

#include <cstring>

namespace emask::firmware::daemon {

RecordRing::RecordRing(std::size_t slots, std::size_t slot_bytes)
    : slot_bytes_(slot_bytes < 1 ? 1 : slot_bytes),
      slots_(slots < 1 ? 1 : slots),
      text_(slots_.size() * slot_bytes_) {}

void RecordRing::push(std::string_view name, std::string_view text) noexcept {
    const std::size_t index = (head_ + size_) % slots_.size();
    Slot& slot = slots_[index];
    std::memcpy(slot.name.data(), name.data(), name.size());
    slot.name_chars = name.size();
    if (!text.empty()) std::memcpy(text_.data() + index * slot_bytes_, text.data(), text.size());
    slot.text_bytes = text.size();
    ++size_;
}

RecordRing::Record RecordRing::front() const noexcept {
    const Slot& slot = slots_[head_];
    return Record{std::string_view(slot.name.data(), slot.name_chars),
                  protocol::ByteSpan(text_.data() + head_ * slot_bytes_, slot.text_bytes)};
}

void RecordRing::pop_front() noexcept {
    head_ = (head_ + 1) % slots_.size();
    --size_;
}

}  // namespace emask::firmware::daemon
