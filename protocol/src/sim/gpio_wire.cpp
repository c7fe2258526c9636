#include "emask/protocol/sim/gpio_wire.hpp"

#include <algorithm>

#include "emask/protocol/bytes.hpp"

namespace emask::protocol::sim {
namespace {

constexpr std::uint8_t kLineInfoUsed = 0x01;
constexpr std::uint8_t kLineInfoOutput = 0x02;
constexpr std::uint8_t kLineInfoActiveLow = 0x04;
constexpr std::uint8_t kLineInfoEdgeEvents = 0x08;

constexpr std::uint8_t kRequestOutput = 0x01;
constexpr std::uint8_t kRequestEdgeEvents = 0x02;
constexpr std::uint8_t kRequestActiveLow = 0x04;
constexpr std::uint8_t kRequestInitialHigh = 0x08;

template <std::size_t N>
void put_header(std::array<std::uint8_t, N>& out, GpioMessageType type, std::uint16_t offset,
                std::uint32_t request_id) noexcept {
    out[0] = static_cast<std::uint8_t>(type);
    out[1] = 0;
    store_le<std::uint16_t>(out.data() + 2, offset);
    store_le<std::uint32_t>(out.data() + 4, request_id);
}

// Copies at most field_bytes - 1 bytes; the rest stays zero (NUL padding).
void put_text(std::uint8_t* field, std::size_t field_bytes, std::string_view text) noexcept {
    const std::size_t n = std::min(text.size(), field_bytes - 1);
    std::copy_n(text.data(), n, field);
}

struct Header {
    GpioMessageType type;
    std::uint16_t offset;
    std::uint32_t request_id;
};

Result<std::string> get_text(std::span<const std::uint8_t> bytes, std::size_t at, std::size_t field_bytes,
                             const char* field) {
    const std::uint8_t* p = bytes.data() + at;
    const std::uint8_t* end = p + field_bytes;
    const std::uint8_t* nul = std::find(p, end, std::uint8_t{0});
    if (nul == end) return fail(ErrorCode::kFieldOutOfRange, field, at + field_bytes - 1);
    for (const std::uint8_t* c = p; c != nul; ++c)
        if (*c < 0x20 || *c > 0x7e)
            return fail(ErrorCode::kFieldOutOfRange, field, at + static_cast<std::size_t>(c - p));
    for (const std::uint8_t* c = nul; c != end; ++c)
        if (*c != 0) return fail(ErrorCode::kBadMagic, field, at + static_cast<std::size_t>(c - p));
    return std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(nul - p));
}

bool zero(std::span<const std::uint8_t> bytes, std::size_t from, std::size_t to, std::size_t& bad) noexcept {
    for (std::size_t i = from; i < to; ++i) {
        if (bytes[i] != 0) {
            bad = i;
            return false;
        }
    }
    return true;
}

Result<GpioStatus> get_status(std::uint8_t v, const char* field, std::size_t at) noexcept {
    if (v > static_cast<std::uint8_t>(GpioStatus::kInvalid))
        return fail(ErrorCode::kFieldOutOfRange, field, at);
    return static_cast<GpioStatus>(v);
}

Result<GpioWireBias> get_bias(std::uint8_t v, const char* field, std::size_t at) noexcept {
    if (v > static_cast<std::uint8_t>(GpioWireBias::kPullDown))
        return fail(ErrorCode::kFieldOutOfRange, field, at);
    return static_cast<GpioWireBias>(v);
}

Result<bool> get_level(std::uint8_t v, const char* field, std::size_t at) noexcept {
    if (v > 1) return fail(ErrorCode::kFieldOutOfRange, field, at);
    return v == 1;
}

std::size_t expected_length(GpioMessageType type) noexcept {
    switch (type) {
        case GpioMessageType::kChipInfoRequest: return kGpioChipInfoRequestBytes;
        case GpioMessageType::kLineInfoRequest: return kGpioLineInfoRequestBytes;
        case GpioMessageType::kLineRequest: return kGpioLineRequestBytes;
        case GpioMessageType::kSetValue: return kGpioSetValueBytes;
        case GpioMessageType::kGetValue: return kGpioGetValueBytes;
        case GpioMessageType::kRelease: return kGpioReleaseBytes;
        case GpioMessageType::kChipInfoReply: return kGpioChipInfoReplyBytes;
        case GpioMessageType::kLineInfoReply: return kGpioLineInfoReplyBytes;
        case GpioMessageType::kLineReply: return kGpioLineReplyBytes;
        case GpioMessageType::kSetReply:
        case GpioMessageType::kGetReply:
        case GpioMessageType::kReleaseReply: return kGpioValueReplyBytes;
        case GpioMessageType::kEdgeEvent: return kGpioEdgeEventBytes;
    }
    return 0;
}

bool known_type(std::uint8_t v) noexcept {
    return (v >= 0x01 && v <= 0x06) || (v >= 0x81 && v <= 0x86) || v == 0x90;
}

Result<GpioMessage> decode_body(std::span<const std::uint8_t> b, const Header& h) {
    std::size_t bad = 0;
    switch (h.type) {
        case GpioMessageType::kChipInfoRequest:
            if (h.offset != 0) return fail(ErrorCode::kFieldOutOfRange, "ChipInfoRequest.offset", 2);
            return GpioMessage(GpioChipInfoRequest{h.request_id});
        case GpioMessageType::kChipInfoReply: {
            if (h.offset != 0) return fail(ErrorCode::kFieldOutOfRange, "ChipInfoReply.offset", 2);
            auto name = get_text(b, 8, kGpioTextBytes, "ChipInfoReply.name");
            if (!name) return name.error();
            auto label = get_text(b, 40, kGpioTextBytes, "ChipInfoReply.label");
            if (!label) return label.error();
            return GpioMessage(GpioChipInfoReply{h.request_id, std::move(*name), std::move(*label),
                                                 load_le<std::uint32_t>(&b[72])});
        }
        case GpioMessageType::kLineInfoRequest:
            return GpioMessage(GpioLineInfoRequest{h.request_id, h.offset});
        case GpioMessageType::kLineInfoReply: {
            GpioLineInfoReply m;
            m.request_id = h.request_id;
            m.offset = h.offset;
            auto status = get_status(b[8], "LineInfoReply.status", 8);
            if (!status) return status.error();
            m.status = *status;
            const std::uint8_t flags = b[9];
            if ((flags & 0xF0) != 0) return fail(ErrorCode::kBadMagic, "LineInfoReply.flags", 9);
            m.used = (flags & kLineInfoUsed) != 0;
            m.output = (flags & kLineInfoOutput) != 0;
            m.active_low = (flags & kLineInfoActiveLow) != 0;
            m.edge_events = (flags & kLineInfoEdgeEvents) != 0;
            auto bias = get_bias(b[10], "LineInfoReply.bias", 10);
            if (!bias) return bias.error();
            m.bias = *bias;
            if (b[11] != 0) return fail(ErrorCode::kBadMagic, "LineInfoReply.reserved", 11);
            auto name = get_text(b, 12, kGpioTextBytes, "LineInfoReply.name");
            if (!name) return name.error();
            m.name = std::move(*name);
            auto consumer = get_text(b, 44, kGpioTextBytes, "LineInfoReply.consumer");
            if (!consumer) return consumer.error();
            m.consumer = std::move(*consumer);
            return GpioMessage(std::move(m));
        }
        case GpioMessageType::kLineRequest: {
            GpioLineRequest m;
            m.request_id = h.request_id;
            m.offset = h.offset;
            const std::uint8_t flags = b[8];
            if ((flags & 0xF0) != 0) return fail(ErrorCode::kBadMagic, "LineRequest.flags", 8);
            m.output = (flags & kRequestOutput) != 0;
            m.edge_events = (flags & kRequestEdgeEvents) != 0;
            m.active_low = (flags & kRequestActiveLow) != 0;
            m.initial_high = (flags & kRequestInitialHigh) != 0;
            auto bias = get_bias(b[9], "LineRequest.bias", 9);
            if (!bias) return bias.error();
            m.bias = *bias;
            if (!zero(b, 10, 12, bad)) return fail(ErrorCode::kBadMagic, "LineRequest.reserved", bad);
            auto name = get_text(b, 12, kGpioTextBytes, "LineRequest.name");
            if (!name) return name.error();
            m.name = std::move(*name);
            auto consumer = get_text(b, 44, kGpioTextBytes, "LineRequest.consumer");
            if (!consumer) return consumer.error();
            m.consumer = std::move(*consumer);
            return GpioMessage(std::move(m));
        }
        case GpioMessageType::kLineReply: {
            GpioLineReply m;
            m.request_id = h.request_id;
            m.offset = h.offset;
            auto status = get_status(b[8], "LineReply.status", 8);
            if (!status) return status.error();
            m.status = *status;
            auto level = get_level(b[9], "LineReply.level", 9);
            if (!level) return level.error();
            m.level_high = *level;
            if (!zero(b, 10, 12, bad)) return fail(ErrorCode::kBadMagic, "LineReply.reserved", bad);
            m.handle = load_le<std::uint32_t>(&b[12]);
            auto text = get_text(b, 16, kGpioReasonBytes, "LineReply.text");
            if (!text) return text.error();
            m.text = std::move(*text);
            return GpioMessage(std::move(m));
        }
        case GpioMessageType::kSetValue: {
            auto level = get_level(b[12], "SetValue.level", 12);
            if (!level) return level.error();
            if (!zero(b, 13, 16, bad)) return fail(ErrorCode::kBadMagic, "SetValue.reserved", bad);
            return GpioMessage(GpioSetValue{h.request_id, h.offset, load_le<std::uint32_t>(&b[8]), *level});
        }
        case GpioMessageType::kGetValue:
            return GpioMessage(GpioGetValue{h.request_id, h.offset, load_le<std::uint32_t>(&b[8])});
        case GpioMessageType::kRelease:
            return GpioMessage(GpioRelease{h.request_id, h.offset, load_le<std::uint32_t>(&b[8])});
        case GpioMessageType::kSetReply:
        case GpioMessageType::kGetReply:
        case GpioMessageType::kReleaseReply: {
            auto status = get_status(b[8], "ValueReply.status", 8);
            if (!status) return status.error();
            auto level = get_level(b[9], "ValueReply.level", 9);
            if (!level) return level.error();
            if (!zero(b, 10, 12, bad)) return fail(ErrorCode::kBadMagic, "ValueReply.reserved", bad);
            return GpioMessage(GpioValueReply{h.type, h.request_id, h.offset, *status, *level});
        }
        case GpioMessageType::kEdgeEvent: {
            if (b[8] != static_cast<std::uint8_t>(GpioWireEdge::kRising) &&
                b[8] != static_cast<std::uint8_t>(GpioWireEdge::kFalling))
                return fail(ErrorCode::kFieldOutOfRange, "EdgeEvent.edge", 8);
            if (!zero(b, 9, 16, bad)) return fail(ErrorCode::kBadMagic, "EdgeEvent.reserved", bad);
            return GpioMessage(GpioEdgeEvent{h.request_id, h.offset, static_cast<GpioWireEdge>(b[8]),
                                             load_le<std::uint64_t>(&b[16])});
        }
    }
    return fail(ErrorCode::kUnknownOpcode, "GpioMessage.type", 0);
}

}  // namespace

const char* to_string(GpioMessageType type) noexcept {
    switch (type) {
        case GpioMessageType::kChipInfoRequest: return "chip-info-request";
        case GpioMessageType::kLineInfoRequest: return "line-info-request";
        case GpioMessageType::kLineRequest: return "line-request";
        case GpioMessageType::kSetValue: return "set-value";
        case GpioMessageType::kGetValue: return "get-value";
        case GpioMessageType::kRelease: return "release";
        case GpioMessageType::kChipInfoReply: return "chip-info-reply";
        case GpioMessageType::kLineInfoReply: return "line-info-reply";
        case GpioMessageType::kLineReply: return "line-reply";
        case GpioMessageType::kSetReply: return "set-reply";
        case GpioMessageType::kGetReply: return "get-reply";
        case GpioMessageType::kReleaseReply: return "release-reply";
        case GpioMessageType::kEdgeEvent: return "edge-event";
    }
    return "unknown";
}

const char* to_string(GpioStatus status) noexcept {
    switch (status) {
        case GpioStatus::kOk: return "ok";
        case GpioStatus::kNotFound: return "not-found";
        case GpioStatus::kBusy: return "busy";
        case GpioStatus::kInvalid: return "invalid";
    }
    return "unknown";
}

std::array<std::uint8_t, kGpioChipInfoRequestBytes> encode_gpio(const GpioChipInfoRequest& m) noexcept {
    std::array<std::uint8_t, kGpioChipInfoRequestBytes> out{};
    put_header(out, GpioMessageType::kChipInfoRequest, 0, m.request_id);
    return out;
}

std::array<std::uint8_t, kGpioChipInfoReplyBytes> encode_gpio(const GpioChipInfoReply& m) noexcept {
    std::array<std::uint8_t, kGpioChipInfoReplyBytes> out{};
    put_header(out, GpioMessageType::kChipInfoReply, 0, m.request_id);
    put_text(out.data() + 8, kGpioTextBytes, m.name);
    put_text(out.data() + 40, kGpioTextBytes, m.label);
    store_le<std::uint32_t>(out.data() + 72, m.line_count);
    return out;
}

std::array<std::uint8_t, kGpioLineInfoRequestBytes> encode_gpio(const GpioLineInfoRequest& m) noexcept {
    std::array<std::uint8_t, kGpioLineInfoRequestBytes> out{};
    put_header(out, GpioMessageType::kLineInfoRequest, m.offset, m.request_id);
    return out;
}

std::array<std::uint8_t, kGpioLineInfoReplyBytes> encode_gpio(const GpioLineInfoReply& m) noexcept {
    std::array<std::uint8_t, kGpioLineInfoReplyBytes> out{};
    put_header(out, GpioMessageType::kLineInfoReply, m.offset, m.request_id);
    out[8] = static_cast<std::uint8_t>(m.status);
    out[9] = static_cast<std::uint8_t>((m.used ? kLineInfoUsed : 0) | (m.output ? kLineInfoOutput : 0) |
                                       (m.active_low ? kLineInfoActiveLow : 0) |
                                       (m.edge_events ? kLineInfoEdgeEvents : 0));
    out[10] = static_cast<std::uint8_t>(m.bias);
    put_text(out.data() + 12, kGpioTextBytes, m.name);
    put_text(out.data() + 44, kGpioTextBytes, m.consumer);
    return out;
}

std::array<std::uint8_t, kGpioLineRequestBytes> encode_gpio(const GpioLineRequest& m) noexcept {
    std::array<std::uint8_t, kGpioLineRequestBytes> out{};
    put_header(out, GpioMessageType::kLineRequest, m.offset, m.request_id);
    out[8] = static_cast<std::uint8_t>(
        (m.output ? kRequestOutput : 0) | (m.edge_events ? kRequestEdgeEvents : 0) |
        (m.active_low ? kRequestActiveLow : 0) | (m.initial_high ? kRequestInitialHigh : 0));
    out[9] = static_cast<std::uint8_t>(m.bias);
    put_text(out.data() + 12, kGpioTextBytes, m.name);
    put_text(out.data() + 44, kGpioTextBytes, m.consumer);
    return out;
}

std::array<std::uint8_t, kGpioLineReplyBytes> encode_gpio(const GpioLineReply& m) noexcept {
    std::array<std::uint8_t, kGpioLineReplyBytes> out{};
    put_header(out, GpioMessageType::kLineReply, m.offset, m.request_id);
    out[8] = static_cast<std::uint8_t>(m.status);
    out[9] = m.level_high ? 1 : 0;
    store_le<std::uint32_t>(out.data() + 12, m.handle);
    put_text(out.data() + 16, kGpioReasonBytes, m.text);
    return out;
}

std::array<std::uint8_t, kGpioSetValueBytes> encode_gpio(const GpioSetValue& m) noexcept {
    std::array<std::uint8_t, kGpioSetValueBytes> out{};
    put_header(out, GpioMessageType::kSetValue, m.offset, m.request_id);
    store_le<std::uint32_t>(out.data() + 8, m.handle);
    out[12] = m.level_high ? 1 : 0;
    return out;
}

std::array<std::uint8_t, kGpioGetValueBytes> encode_gpio(const GpioGetValue& m) noexcept {
    std::array<std::uint8_t, kGpioGetValueBytes> out{};
    put_header(out, GpioMessageType::kGetValue, m.offset, m.request_id);
    store_le<std::uint32_t>(out.data() + 8, m.handle);
    return out;
}

std::array<std::uint8_t, kGpioReleaseBytes> encode_gpio(const GpioRelease& m) noexcept {
    std::array<std::uint8_t, kGpioReleaseBytes> out{};
    put_header(out, GpioMessageType::kRelease, m.offset, m.request_id);
    store_le<std::uint32_t>(out.data() + 8, m.handle);
    return out;
}

std::array<std::uint8_t, kGpioValueReplyBytes> encode_gpio(const GpioValueReply& m) noexcept {
    std::array<std::uint8_t, kGpioValueReplyBytes> out{};
    put_header(out, m.type, m.offset, m.request_id);
    out[8] = static_cast<std::uint8_t>(m.status);
    out[9] = m.level_high ? 1 : 0;
    return out;
}

std::array<std::uint8_t, kGpioEdgeEventBytes> encode_gpio(const GpioEdgeEvent& m) noexcept {
    std::array<std::uint8_t, kGpioEdgeEventBytes> out{};
    put_header(out, GpioMessageType::kEdgeEvent, m.offset, m.sequence);
    out[8] = static_cast<std::uint8_t>(m.edge);
    store_le<std::uint64_t>(out.data() + 16, m.timestamp_us);
    return out;
}

Result<GpioMessage> decode_gpio_message(std::span<const std::uint8_t> bytes) {
    if (bytes.empty()) return fail(ErrorCode::kWrongLength, "GpioMessage", 0);
    if (!known_type(bytes[0])) return fail(ErrorCode::kUnknownOpcode, "GpioMessage.type", 0);
    const auto type = static_cast<GpioMessageType>(bytes[0]);
    if (bytes.size() != expected_length(type)) {
        // The offset names where the record stops matching its type.
        const std::size_t at = std::min(bytes.size(), expected_length(type));
        return fail(ErrorCode::kWrongLength, to_string(type), at);
    }
    if (bytes[1] != 0) return fail(ErrorCode::kBadMagic, "GpioMessage.reserved", 1);
    const Header h{type, load_le<std::uint16_t>(&bytes[2]), load_le<std::uint32_t>(&bytes[4])};
    return decode_body(bytes, h);
}

}  // namespace emask::protocol::sim
