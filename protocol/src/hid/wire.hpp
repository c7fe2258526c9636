// Internal helpers shared by the HID codecs: fixed-offset field access on a
// report whose length has already been checked, 24-bit coordinates, padding.
#pragma once

#include <cstddef>
#include <cstdint>

#include "emask/protocol/bytes.hpp"
#include "emask/protocol/error.hpp"
#include "emask/protocol/hid/report.hpp"

namespace emask::protocol::hid::detail {

// Precondition for get/put: offset + sizeof(T) <= bytes.size(). Every caller
// reads at offsets below a length it checked first.
template <WireInteger T>
T get(ByteSpan bytes, std::size_t offset) noexcept {
    return load_le<T>(bytes.data() + offset);
}

template <WireInteger T>
void put(MutableByteSpan bytes, std::size_t offset, T value) noexcept {
    store_le<T>(bytes.data() + offset, value);
}

inline constexpr std::int32_t kI24Min = -(1 << 23);
inline constexpr std::int32_t kI24Max = (1 << 23) - 1;

// Signed 24-bit little-endian, two's complement. Same precondition (3 bytes).
inline std::int32_t get_i24(ByteSpan bytes, std::size_t offset) noexcept {
    std::uint32_t u = static_cast<std::uint32_t>(bytes[offset]) |
                      (static_cast<std::uint32_t>(bytes[offset + 1]) << 8) |
                      (static_cast<std::uint32_t>(bytes[offset + 2]) << 16);
    if (u & 0x800000U) u |= 0xFF000000U;
    return static_cast<std::int32_t>(u);
}

// Precondition: kI24Min <= value <= kI24Max (checked by the encoders).
inline void put_i24(MutableByteSpan bytes, std::size_t offset, std::int32_t value) noexcept {
    const auto u = static_cast<std::uint32_t>(value);
    bytes[offset] = static_cast<std::uint8_t>(u);
    bytes[offset + 1] = static_cast<std::uint8_t>(u >> 8);
    bytes[offset + 2] = static_cast<std::uint8_t>(u >> 16);
}

constexpr bool fits_i24(std::int32_t value) noexcept { return value >= kI24Min && value <= kI24Max; }

// Offset of the first non-zero byte at or after `from`, or bytes.size().
inline std::size_t first_nonzero(ByteSpan bytes, std::size_t from) noexcept {
    for (std::size_t i = from; i < bytes.size(); ++i) {
        if (bytes[i] != 0) return i;
    }
    return bytes.size();
}

// The checks every report decoder starts with: exact length, then the id.
// `length_field` and `id_field` are the names reported ("Status",
// "Status.report_id").
inline Result<ReportSize> check_report(ByteSpan report, ReportId expected, const char* length_field,
                                       const char* id_field) noexcept {
    const auto size = report_size_for_length(report.size());
    if (!size) return fail(ErrorCode::kWrongLength, length_field, report.size());
    if (report[0] != static_cast<std::uint8_t>(expected)) return fail(ErrorCode::kUnknownReport, id_field, 0);
    return *size;
}

// The start of every report encoder: the buffer must be exactly one report;
// it is zero-filled (padding) and gets the id.
inline Result<ReportSize> begin_report(MutableByteSpan out, ReportId id, const char* length_field) noexcept {
    const auto size = report_size_for_length(out.size());
    if (!size) return fail(ErrorCode::kWrongLength, length_field, out.size());
    for (auto& b : out) b = 0;
    out[0] = static_cast<std::uint8_t>(id);
    return *size;
}

}  // namespace emask::protocol::hid::detail
