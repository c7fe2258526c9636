// The record queue of the storage worker: fixed slots whose buffers are all
// allocated at construction, so append_record() only copies bytes (no
// allocation on the real-time path). One producer side (under the worker's
// inbox lock) and one consumer, the worker thread, which reads the oldest
// slot in place while writing it to disk and releases it afterwards; the
// producer never writes that slot while it is queued.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "emask/protocol/bytes.hpp"

namespace emask::firmware::daemon {

class RecordRing {
public:
    // The protocol's blob names are at most 32 chars (BlobName).
    static constexpr std::size_t kMaxNameChars = 32;

    struct Record {
        std::string_view name;
        protocol::ByteSpan text;
    };

    // slots, slot_bytes >= 1. Allocates slots * slot_bytes bytes.
    RecordRing(std::size_t slots, std::size_t slot_bytes);

    std::size_t slot_bytes() const noexcept { return slot_bytes_; }
    std::size_t capacity() const noexcept { return slots_.size(); }
    std::size_t size() const noexcept { return size_; }
    bool empty() const noexcept { return size_ == 0; }
    bool full() const noexcept { return size_ == slots_.size(); }

    // Copies `name` and `text` into the next slot. Preconditions: !full(),
    // name.size() <= kMaxNameChars, text.size() <= slot_bytes().
    void push(std::string_view name, std::string_view text) noexcept;
    // The oldest record, valid until pop_front(). Precondition: !empty().
    Record front() const noexcept;
    void pop_front() noexcept;

private:
    struct Slot {
        std::array<char, kMaxNameChars> name{};
        std::size_t name_chars = 0;
        std::size_t text_bytes = 0;
    };
    std::size_t slot_bytes_;
    std::vector<Slot> slots_;
    std::vector<std::uint8_t> text_;  // slots * slot_bytes, slot i at i * slot_bytes
    std::size_t head_ = 0;
    std::size_t size_ = 0;
};

}  // namespace emask::firmware::daemon
