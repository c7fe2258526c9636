// Typed decode errors shared by every wire format in protocol/.
//
// A decoder never throws and never reads out of bounds: it returns either the
// decoded value or a DecodeError that says what was wrong and where.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <variant>

namespace emask::protocol {

enum class ErrorCode : std::uint8_t {
    kWrongLength = 1,  // the buffer is shorter or longer than the format allows
    kUnknownReport,    // HID report id not defined by this protocol version
    kUnknownOpcode,    // command opcode, SDO command specifier, NMT command, ...
    kBadCrc,           // checksum mismatch
    kFieldOutOfRange,  // a field holds a value outside its documented range
    kBadMagic,         // a fixed marker or reserved field is not what it must be
    kInconsistent,     // fields disagree with each other (e.g. count vs length)
};

// Short stable name of an error code, e.g. "wrong-length".
const char* to_string(ErrorCode code) noexcept;

struct DecodeError {
    ErrorCode code;
    // Which field or element was wrong, e.g. "CentroidFrame.spot_count".
    // Always a string literal: decoders do not allocate on the error path.
    const char* field;
    // Byte offset in the input where the problem was found.
    std::size_t offset;

    // "CentroidFrame.spot_count at byte 21: field-out-of-range"
    std::string message() const;
};

// Minimal expected<T, DecodeError> (std::expected is C++23; we build with
// C++20 on GCC 12).
template <typename T>
class [[nodiscard]] Result {
public:
    Result(T value) : v_(std::move(value)) {}  // NOLINT: implicit by design
    Result(DecodeError error) : v_(error) {}   // NOLINT: implicit by design

    bool ok() const noexcept { return v_.index() == 0; }
    explicit operator bool() const noexcept { return ok(); }

    // Precondition: ok().
    T& value() & { return std::get<0>(v_); }
    const T& value() const& { return std::get<0>(v_); }
    T&& value() && { return std::get<0>(std::move(v_)); }
    T* operator->() { return &std::get<0>(v_); }
    const T* operator->() const { return &std::get<0>(v_); }
    T& operator*() & { return value(); }
    const T& operator*() const& { return value(); }
    T&& operator*() && { return std::move(*this).value(); }

    // Precondition: !ok().
    const DecodeError& error() const { return std::get<1>(v_); }

private:
    std::variant<T, DecodeError> v_;
};

// Shorthand used by decoders: `return fail(ErrorCode::kWrongLength, "Nmt", 0);`
constexpr DecodeError fail(ErrorCode code, const char* field, std::size_t offset) noexcept {
    return DecodeError{code, field, offset};
}

}  // namespace emask::protocol
