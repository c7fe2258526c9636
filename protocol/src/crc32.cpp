#include "emask/protocol/crc32.hpp"

#include <array>

namespace emask::protocol {
namespace {

// Table-driven, one byte at a time: blobs are at most a few MB and are
// checksummed off the real-time path, so slicing-by-8 is not worth its size.
constexpr std::array<std::uint32_t, 256> make_table() noexcept {
    std::array<std::uint32_t, 256> table{};
    for (std::uint32_t i = 0; i < 256; ++i) {
        std::uint32_t c = i;
        for (int k = 0; k < 8; ++k) c = (c & 1U) ? (0xEDB88320U ^ (c >> 1)) : (c >> 1);
        table[i] = c;
    }
    return table;
}

constexpr auto kTable = make_table();

}  // namespace

std::uint32_t crc32_update(std::uint32_t crc, ByteSpan data) noexcept {
    std::uint32_t c = crc ^ 0xFFFFFFFFU;
    for (std::uint8_t b : data) c = kTable[(c ^ b) & 0xFFU] ^ (c >> 8);
    return c ^ 0xFFFFFFFFU;
}

std::uint32_t crc32(ByteSpan data) noexcept { return crc32_update(0, data); }

}  // namespace emask::protocol
