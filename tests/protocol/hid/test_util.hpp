// Helpers for the HID tests. Golden vectors are written by hand from
// docs/protocol.md; `report()` only appends the zero padding the spec demands
// (it never calls an encoder).
#pragma once

#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string_view>
#include <vector>

#include "emask/protocol/error.hpp"

namespace emask::protocol::hid::test {

using Bytes = std::vector<std::uint8_t>;

// `head` followed by zeros up to n bytes.
inline Bytes report(std::initializer_list<std::uint8_t> head, std::size_t n) {
    Bytes b(head);
    b.resize(n, 0);
    return b;
}

// Encodes into a buffer of n bytes pre-filled with garbage, so that an
// encoder that forgot to write padding is caught.
template <typename T>
Bytes encoded(const T& value, std::size_t n) {
    Bytes out(n, 0xA5);
    auto r = encode(value, MutableByteSpan(out));
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message());
    if (r.ok()) {
        EXPECT_EQ(*r, n);
    }
    return out;
}

template <typename R>
void expect_error(const R& result, ErrorCode code, std::string_view field,
                  std::optional<std::size_t> offset = std::nullopt) {
    ASSERT_FALSE(result.ok()) << "expected " << to_string(code) << " on " << field;
    EXPECT_EQ(result.error().code, code) << result.error().message();
    EXPECT_EQ(std::string_view(result.error().field), field) << result.error().message();
    if (offset) {
        EXPECT_EQ(result.error().offset, *offset) << result.error().message();
    }
}

// Every length a decoder must refuse, whatever it decodes.
inline constexpr std::size_t kBadLengths[] = {0, 1, 2, 9, 63, 65, 128, 512, 1023, 1025, 2048};

}  // namespace emask::protocol::hid::test
