#include "emask/drivers/device_url.hpp"

#include <charconv>
#include <cstdio>
#include <string>

namespace emask::drivers {
namespace {

Status invalid(std::string_view what, std::string_view text, const std::string& why) {
    return Status(StatusCode::kInvalidArgument,
                  std::string(what) + " = \"" + std::string(text) + "\": " + why);
}

bool valid_scheme_char(char c) noexcept {
    return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '+' || c == '-';
}

}  // namespace

std::string DeviceUrl::field(std::size_t i, std::string_view fallback) const {
    if (i < fields.size() && !fields[i].empty()) return fields[i];
    return std::string(fallback);
}

Expected<DeviceUrl> parse_device_url(std::string_view text, std::string_view what) {
    if (text.empty()) return invalid(what, text, "empty device URL (expected scheme:device)");
    const auto colon = text.find(':');
    if (colon == std::string_view::npos)
        return invalid(what, text, "no scheme (expected scheme:device, e.g. socketcan:can0)");
    const std::string_view scheme = text.substr(0, colon);
    if (scheme.empty()) return invalid(what, text, "empty scheme before ':'");
    for (char c : scheme) {
        if (!valid_scheme_char(c)) return invalid(what, text, "scheme may only hold a-z 0-9 + -");
    }
    DeviceUrl url;
    url.text = std::string(text);
    url.scheme = std::string(scheme);
    std::string_view rest = text.substr(colon + 1);
    if (rest.empty()) return invalid(what, text, "nothing after the scheme");
    while (true) {
        const auto next = rest.find(':');
        url.fields.emplace_back(rest.substr(0, next));
        if (next == std::string_view::npos) break;
        rest = rest.substr(next + 1);
    }
    return url;
}

Expected<long long> parse_int_field(std::string_view text, long long min, long long max,
                                    std::string_view what) {
    long long v = 0;
    const auto* end = text.data() + text.size();
    const auto [ptr, ec] = std::from_chars(text.data(), end, v, 10);
    if (text.empty() || ec != std::errc() || ptr != end) return invalid(what, text, "not a decimal integer");
    if (v < min || v > max)
        return invalid(what, text, "out of range [" + std::to_string(min) + ", " + std::to_string(max) + "]");
    return v;
}

Expected<unsigned long long> parse_hex_field(std::string_view text, unsigned long long max,
                                             std::string_view what) {
    std::string_view digits = text;
    if (digits.size() > 2 && digits[0] == '0' && (digits[1] == 'x' || digits[1] == 'X'))
        digits.remove_prefix(2);
    unsigned long long v = 0;
    const auto* end = digits.data() + digits.size();
    const auto [ptr, ec] = std::from_chars(digits.data(), end, v, 16);
    if (digits.empty() || ec != std::errc() || ptr != end)
        return invalid(what, text, "not a hexadecimal number");
    if (v > max) {
        char limit[32];
        std::snprintf(limit, sizeof limit, "%llx", max);
        return invalid(what, text, std::string("out of range (max 0x") + limit + ")");
    }
    return v;
}

}  // namespace emask::drivers
