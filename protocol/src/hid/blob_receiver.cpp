#include "emask/protocol/hid/blob_receiver.hpp"

#include "emask/protocol/crc32.hpp"

namespace emask::protocol::hid {

void BlobReceiver::begin(const FetchBlobReply& info) noexcept {
    info_ = info;
    active_ = true;
    received_ = 0;
    crc_ = 0;
}

bool BlobReceiver::resume(const FetchBlobReply& info) noexcept {
    if (!active_ || info.total_length != info_.total_length || info.crc32 != info_.crc32) return false;
    info_.blob_id = info.blob_id;  // the device may tag the new transfer differently
    return true;
}

BlobReceiver::Outcome BlobReceiver::accept(const BlobChunk& chunk) noexcept {
    if (!active_ || chunk.blob_id != info_.blob_id) return Outcome::kNotOurs;
    const std::uint64_t end = std::uint64_t{chunk.offset} + chunk.length;
    if (end > info_.total_length) return Outcome::kOverrun;
    if (chunk.offset != received_) {
        // Entirely before the resume point: a repeat. Anything else means
        // bytes between received_ and chunk.offset were lost.
        return end <= received_ ? Outcome::kDuplicate : Outcome::kGap;
    }
    crc_ = crc32_update(crc_, chunk.data_bytes());
    received_ = static_cast<std::uint32_t>(end);
    if (received_ < info_.total_length) return Outcome::kAppended;
    active_ = false;
    return crc_ == info_.crc32 ? Outcome::kComplete : Outcome::kCrcMismatch;
}

}  // namespace emask::protocol::hid
