// Host-side bookkeeping of one blob transfer: appends chunks in order, keeps
// the running CRC-32, tells where to resume with fetch-blob(offset) after a
// lost chunk, and checks the whole blob's CRC-32 and length at the end.
// The bytes themselves go wherever the caller writes chunk.data_bytes().
#pragma once

#include <cstdint>

#include "emask/protocol/hid/blob_chunk.hpp"
#include "emask/protocol/hid/reply_payloads.hpp"

namespace emask::protocol::hid {

class BlobReceiver {
public:
    enum class Outcome : std::uint8_t {
        kAppended,     // write chunk.data_bytes() at chunk.offset
        kComplete,     // as kAppended, and the whole blob's CRC-32 matched
        kCrcMismatch,  // as kAppended, but the whole blob's CRC-32 did not match: discard it
        kDuplicate,    // data already received (e.g. after a resume): ignore
        kGap,          // data was lost before this chunk: fetch-blob(resume_offset())
        kOverrun,      // chunk extends past total_length: the transfer is broken
        kNotOurs,      // another blob_id, or no transfer in progress: ignore
    };

    // Starts a transfer from offset 0.
    void begin(const FetchBlobReply& info) noexcept;

    // Continues after a fetch-blob(resume_offset()) answered with `info`.
    // Returns false (and does nothing) if the blob changed (length or CRC
    // differ): call begin() and fetch from 0.
    bool resume(const FetchBlobReply& info) noexcept;

    Outcome accept(const BlobChunk& chunk) noexcept;

    bool active() const noexcept { return active_; }
    std::uint32_t resume_offset() const noexcept { return received_; }
    std::uint32_t total_length() const noexcept { return info_.total_length; }

private:
    FetchBlobReply info_{};
    bool active_ = false;
    std::uint32_t received_ = 0;
    std::uint32_t crc_ = 0;
};

}  // namespace emask::protocol::hid
