// A string of at most N chars stored inline (no allocation), for the
// NUL-padded text fields of the HID protocol. Which characters are allowed is
// up to each codec; FixedString itself only bounds the length.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string_view>

namespace emask::protocol::hid {

template <std::size_t N>
class FixedString {
public:
    constexpr FixedString() = default;

    // nullopt if `text` is longer than N.
    static constexpr std::optional<FixedString> from(std::string_view text) noexcept {
        if (text.size() > N) return std::nullopt;
        FixedString s;
        for (std::size_t i = 0; i < text.size(); ++i) s.chars_[i] = text[i];
        s.size_ = text.size();
        return s;
    }

    static constexpr std::size_t capacity() noexcept { return N; }
    constexpr std::size_t size() const noexcept { return size_; }
    constexpr bool empty() const noexcept { return size_ == 0; }
    constexpr std::string_view view() const noexcept { return {chars_.data(), size_}; }

    friend constexpr bool operator==(const FixedString& a, const FixedString& b) noexcept {
        return a.view() == b.view();
    }

private:
    std::array<char, N> chars_{};
    std::size_t size_ = 0;
};

}  // namespace emask::protocol::hid
