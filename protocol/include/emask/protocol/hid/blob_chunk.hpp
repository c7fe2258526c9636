// BlobChunk (Report ID 0x04, input): a slice of a blob (a session file) sent
// after the FetchBlobReply of a fetch-blob. Layout: docs/protocol.md §1.9.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "emask/protocol/bytes.hpp"
#include "emask/protocol/error.hpp"
#include "emask/protocol/hid/capacity.hpp"

namespace emask::protocol::hid {

struct BlobChunk {
    std::uint16_t blob_id = 0;  // FetchBlobReply.blob_id of this transfer
    std::uint32_t offset = 0;   // position of data[0] in the blob; offset + length <= 2^32
    std::uint16_t length = 0;   // <= blob_data_capacity(size)
    std::array<std::uint8_t, kMaxBlobChunkBytes> data{};

    ByteSpan data_bytes() const noexcept { return {data.data(), length}; }
};

// Compares the header and the first `length` data bytes.
bool operator==(const BlobChunk& a, const BlobChunk& b) noexcept;

// Errors (field names "BlobChunk.*", offsets into the report):
//   kWrongLength (not 64/1024), kUnknownReport (byte 0 != 0x04),
//   kInconsistent (length > capacity, offset + length > 2^32),
//   kBadMagic (padding after the data not zero).
Result<BlobChunk> decode_blob_chunk(ByteSpan report);

// Writes exactly report.size() (64 or 1024) bytes. Errors: kWrongLength for
// any other buffer size; the decoder's consistency cases.
Result<std::size_t> encode(const BlobChunk& chunk, MutableByteSpan report);

}  // namespace emask::protocol::hid
