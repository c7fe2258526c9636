// Helpers shared by the CANopen tests: literal frames and typed-error checks.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <string_view>

#include "emask/protocol/canopen/frame.hpp"
#include "emask/protocol/error.hpp"

namespace emask::protocol::canopen::test {

// A frame written out by hand: id and data bytes, everything else zero.
inline CanFrame frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
    CanFrame f;
    f.can_id = id;
    f.len = static_cast<std::uint8_t>(bytes.size());
    std::copy_n(bytes.begin(), std::min<std::size_t>(bytes.size(), 8), f.data.begin());
    return f;
}

template <typename T>
::testing::AssertionResult fails_with(const Result<T>& r, ErrorCode code, std::string_view field) {
    if (r.ok())
        return ::testing::AssertionFailure() << "decoded, expected " << to_string(code) << " " << field;
    const DecodeError& e = r.error();
    if (e.code != code || e.field == nullptr || field != e.field) {
        return ::testing::AssertionFailure()
               << "got " << e.message() << ", expected " << to_string(code) << " " << field;
    }
    return ::testing::AssertionSuccess();
}

}  // namespace emask::protocol::canopen::test
