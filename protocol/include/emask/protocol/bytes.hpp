// Bounds-checked little-endian byte access for encoders and decoders.
//
// Every wire format in emask is little-endian (USB HID, CANopen and our own
// blob headers; Modbus registers are 16-bit words handled by libmodbus).
// ByteReader never reads past its span: a read that would overrun returns
// false and leaves the output untouched, so decoders turn it into a
// kWrongLength error naming the field.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <type_traits>

namespace emask::protocol {

using ByteSpan = std::span<const std::uint8_t>;
using MutableByteSpan = std::span<std::uint8_t>;

template <typename T>
concept WireInteger = std::is_integral_v<T> &&(sizeof(T) <= 8);

// Load an unsigned or signed little-endian integer. Precondition: bytes has at
// least sizeof(T) bytes (checked by the callers below).
template <WireInteger T>
constexpr T load_le(const std::uint8_t* p) noexcept {
    using U = std::make_unsigned_t<T>;
    U v = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) {
        v = static_cast<U>(v | (static_cast<U>(p[i]) << (8 * i)));
    }
    return static_cast<T>(v);
}

template <WireInteger T>
constexpr void store_le(std::uint8_t* p, T value) noexcept {
    using U = std::make_unsigned_t<T>;
    const U v = static_cast<U>(value);
    for (std::size_t i = 0; i < sizeof(T); ++i) {
        p[i] = static_cast<std::uint8_t>(v >> (8 * i));
    }
}

class ByteReader {
public:
    constexpr explicit ByteReader(ByteSpan bytes) noexcept : bytes_(bytes) {}

    constexpr std::size_t offset() const noexcept { return pos_; }
    constexpr std::size_t remaining() const noexcept { return bytes_.size() - pos_; }
    constexpr ByteSpan rest() const noexcept { return bytes_.subspan(pos_); }

    template <WireInteger T>
    constexpr bool read(T& out) noexcept {
        if (remaining() < sizeof(T)) return false;
        out = load_le<T>(bytes_.data() + pos_);
        pos_ += sizeof(T);
        return true;
    }

    // A view of the next n bytes (no copy).
    constexpr bool read_span(std::size_t n, ByteSpan& out) noexcept {
        if (remaining() < n) return false;
        out = bytes_.subspan(pos_, n);
        pos_ += n;
        return true;
    }

    constexpr bool skip(std::size_t n) noexcept {
        if (remaining() < n) return false;
        pos_ += n;
        return true;
    }

private:
    ByteSpan bytes_;
    std::size_t pos_ = 0;
};

class ByteWriter {
public:
    constexpr explicit ByteWriter(MutableByteSpan bytes) noexcept : bytes_(bytes) {}

    constexpr std::size_t offset() const noexcept { return pos_; }
    constexpr std::size_t remaining() const noexcept { return bytes_.size() - pos_; }

    template <WireInteger T>
    constexpr bool write(T value) noexcept {
        if (remaining() < sizeof(T)) return false;
        store_le<T>(bytes_.data() + pos_, value);
        pos_ += sizeof(T);
        return true;
    }

    bool write_bytes(ByteSpan data) noexcept {
        if (remaining() < data.size()) return false;
        if (!data.empty()) std::memcpy(bytes_.data() + pos_, data.data(), data.size());
        pos_ += data.size();
        return true;
    }

    // Zero-fill n bytes (reserved fields and padding are always zero on the wire).
    constexpr bool zeros(std::size_t n) noexcept {
        if (remaining() < n) return false;
        for (std::size_t i = 0; i < n; ++i) bytes_[pos_ + i] = 0;
        pos_ += n;
        return true;
    }

private:
    MutableByteSpan bytes_;
    std::size_t pos_ = 0;
};

}  // namespace emask::protocol
