#include "emask/drivers/can_frame_text.hpp"

#include <cstdio>

namespace emask::drivers {
namespace {

int hex_value(char c) noexcept {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

Status bad(std::string_view text, const char* why) {
    return Status(StatusCode::kInvalidArgument, "CAN frame \"" + std::string(text) + "\": " + why +
                                                    " (expected ID#DATA, e.g. 123#DEADBEEF)");
}

}  // namespace

Expected<CanFrame> parse_can_frame_text(std::string_view text) {
    const auto hash = text.find('#');
    if (hash == std::string_view::npos) return bad(text, "no '#'");
    const std::string_view id_text = text.substr(0, hash);
    std::string_view rest = text.substr(hash + 1);
    if (!rest.empty() && rest.front() == '#') return bad(text, "CAN FD frames are not supported");
    if (id_text.size() != 3 && id_text.size() != 8)
        return bad(text, "the id needs 3 hex digits (11 bit) or 8 (29 bit)");
    std::uint32_t id = 0;
    for (char c : id_text) {
        const int v = hex_value(c);
        if (v < 0) return bad(text, "the id is not hexadecimal");
        id = (id << 4) | static_cast<std::uint32_t>(v);
    }
    CanFrame f{};
    if (id_text.size() == 3) {
        if (id > kCanSffMask) return bad(text, "an 11-bit id is at most 7FF");
        f.can_id = id;
    } else {
        if (id > kCanEffMask) return bad(text, "a 29-bit id is at most 1FFFFFFF");
        f.can_id = id | kCanEffFlag;
    }
    if (!rest.empty() && (rest.front() == 'R' || rest.front() == 'r')) {
        f.can_id |= kCanRtrFlag;
        rest.remove_prefix(1);
        if (rest.empty()) return f;
        if (rest.size() != 1 || rest.front() < '0' || rest.front() > '8')
            return bad(text, "a remote frame takes one length digit 0..8");
        f.len = static_cast<std::uint8_t>(rest.front() - '0');
        return f;
    }
    std::size_t n = 0;
    for (std::size_t i = 0; i < rest.size();) {
        if (rest[i] == '.') {
            ++i;
            continue;
        }
        if (rest[i] == '_') return bad(text, "a DLC above 8 is not supported");
        if (i + 1 >= rest.size() || rest[i + 1] == '.')
            return bad(text, "data needs two hex digits per byte");
        const int hi = hex_value(rest[i]);
        const int lo = hex_value(rest[i + 1]);
        if (hi < 0 || lo < 0) return bad(text, "data is not hexadecimal");
        if (n == 8) return bad(text, "more than 8 data bytes");
        f.data[n++] = static_cast<std::uint8_t>(hi * 16 + lo);
        i += 2;
    }
    f.len = static_cast<std::uint8_t>(n);
    return f;
}

std::string format_can_frame_text(const CanFrame& frame) {
    char buf[48];
    int pos = 0;
    if (frame.can_id & (kCanEffFlag | kCanErrFlag))
        pos = std::snprintf(buf, sizeof buf, "%08X#", frame.can_id & kCanEffMask);
    else
        pos = std::snprintf(buf, sizeof buf, "%03X#", frame.can_id & kCanSffMask);
    if (frame.can_id & kCanRtrFlag) {
        if (frame.len > 0)
            std::snprintf(buf + pos, sizeof buf - static_cast<std::size_t>(pos), "R%u", frame.len);
        else
            std::snprintf(buf + pos, sizeof buf - static_cast<std::size_t>(pos), "R");
        return buf;
    }
    const unsigned len = frame.len <= 8 ? frame.len : 8;
    for (unsigned i = 0; i < len; ++i)
        pos += std::snprintf(buf + pos, sizeof buf - static_cast<std::size_t>(pos), "%02X", frame.data[i]);
    return buf;
}

std::string format_can_log_line(const CanRx& rx, std::string_view interface) {
    char stamp[40];
    std::snprintf(stamp, sizeof stamp, "(%llu.%06llu) ",
                  static_cast<unsigned long long>(rx.timestamp_us / 1'000'000),
                  static_cast<unsigned long long>(rx.timestamp_us % 1'000'000));
    std::string line = stamp;
    line += interface;
    line += ' ';
    line += format_can_frame_text(rx.frame);
    if (rx.error) line += "  ERROR: " + describe(*rx.error);
    if (rx.own) line += "  (own)";
    return line;
}

}  // namespace emask::drivers
