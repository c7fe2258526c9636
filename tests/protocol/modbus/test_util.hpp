// Helpers shared by the Modbus tests.
#pragma once

#include <gtest/gtest.h>

#include <string_view>

#include "emask/protocol/error.hpp"

namespace emask::protocol::modbus::test {

template <typename T>
::testing::AssertionResult fails_with(const Result<T>& r, ErrorCode code, std::string_view field) {
    if (r.ok())
        return ::testing::AssertionFailure() << "accepted, expected " << to_string(code) << " " << field;
    const DecodeError& e = r.error();
    if (e.code != code || e.field == nullptr || field != e.field) {
        return ::testing::AssertionFailure()
               << "got " << e.message() << ", expected " << to_string(code) << " " << field;
    }
    return ::testing::AssertionSuccess();
}

}  // namespace emask::protocol::modbus::test
