// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320, init and final XOR
// 0xFFFFFFFF): the same CRC as zlib's crc32() and PNG, so a host can check a
// fetched blob with any standard tool.
#pragma once

#include <cstdint>

#include "emask/protocol/bytes.hpp"

namespace emask::protocol {

// One-shot CRC of `data`.
std::uint32_t crc32(ByteSpan data) noexcept;

// Incremental form: crc32_update(crc32_update(0, a), b) == crc32(a ++ b).
std::uint32_t crc32_update(std::uint32_t crc, ByteSpan data) noexcept;

}  // namespace emask::protocol
