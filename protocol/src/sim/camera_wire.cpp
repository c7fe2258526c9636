#include "emask/protocol/sim/camera_wire.hpp"

#include <algorithm>
#include <cstring>
#include <optional>

#include "emask/protocol/bytes.hpp"

namespace emask::protocol::sim {
namespace {

constexpr std::uint8_t kConfigFlagExposure = 0x01;
constexpr std::uint8_t kConfigFlagGain = 0x02;
constexpr std::uint8_t kReplyFlagAdjusted = 0x01;
constexpr std::uint8_t kExposureFlagGain = 0x01;

bool known_type(std::uint8_t v) noexcept {
    switch (static_cast<CameraMsg>(v)) {
        case CameraMsg::kGetInfo:
        case CameraMsg::kValidate:
        case CameraMsg::kConfigure:
        case CameraMsg::kStart:
        case CameraMsg::kStop:
        case CameraMsg::kSetExposure:
        case CameraMsg::kRelease:
        case CameraMsg::kInfo:
        case CameraMsg::kValidateReply:
        case CameraMsg::kConfigureReply:
        case CameraMsg::kAck:
        case CameraMsg::kExposureReply:
        case CameraMsg::kFrameReady:
        case CameraMsg::kError: return true;
    }
    return false;
}

bool valid_format(std::uint8_t v) noexcept { return v == 1 || v == 2; }

std::size_t put_header(std::span<std::uint8_t> out, std::size_t length, CameraMsg type,
                       std::uint8_t flags) noexcept {
    if (out.size() < length) return 0;
    std::fill_n(out.begin(), length, std::uint8_t{0});
    out[0] = static_cast<std::uint8_t>(type);
    out[1] = flags;
    return length;
}

// Checks type, exact (or minimum, when `at_least`) length, reserved bytes
// 2..3 and, unless `flag_mask` allows them, the flags byte.
std::optional<DecodeError> check_header(std::span<const std::uint8_t> bytes, CameraMsg type,
                                        std::size_t length, const char* what, std::uint8_t flag_mask = 0,
                                        bool at_least = false) noexcept {
    if (bytes.size() < kCameraHeaderBytes) return fail(ErrorCode::kWrongLength, what, 0);
    if (bytes[0] != static_cast<std::uint8_t>(type)) return fail(ErrorCode::kUnknownOpcode, what, 0);
    if (at_least ? bytes.size() < length : bytes.size() != length)
        return fail(ErrorCode::kWrongLength, what, std::min(bytes.size(), length));
    if ((bytes[1] & ~flag_mask) != 0) return fail(ErrorCode::kBadMagic, what, 1);
    if (bytes[2] != 0 || bytes[3] != 0) return fail(ErrorCode::kBadMagic, what, 2);
    return std::nullopt;
}

void put_body(std::uint8_t* p, const CameraConfigBody& b) noexcept {
    store_le<std::uint32_t>(p + 0, b.width_px);
    store_le<std::uint32_t>(p + 4, b.height_px);
    p[8] = static_cast<std::uint8_t>(b.format);
    p[9] = static_cast<std::uint8_t>((b.has_exposure ? kConfigFlagExposure : 0) |
                                     (b.has_gain ? kConfigFlagGain : 0));
    store_le<std::uint32_t>(p + 12, b.frame_duration_us);
    store_le<std::uint32_t>(p + 16, b.has_exposure ? b.exposure_us : 0U);
    store_le<std::uint32_t>(p + 20, b.has_gain ? b.gain_milli : 0U);
    store_le<std::uint32_t>(p + 24, b.buffer_count);
}

// `base` is the body's offset in the record, for error offsets.
Result<CameraConfigBody> get_body(const std::uint8_t* p, std::size_t base) noexcept {
    CameraConfigBody b;
    b.width_px = load_le<std::uint32_t>(p + 0);
    b.height_px = load_le<std::uint32_t>(p + 4);
    if (!valid_format(p[8])) return fail(ErrorCode::kFieldOutOfRange, "CameraConfig.format", base + 8);
    b.format = static_cast<SimPixelFormat>(p[8]);
    if ((p[9] & ~(kConfigFlagExposure | kConfigFlagGain)) != 0)
        return fail(ErrorCode::kBadMagic, "CameraConfig.flags", base + 9);
    b.has_exposure = (p[9] & kConfigFlagExposure) != 0;
    b.has_gain = (p[9] & kConfigFlagGain) != 0;
    if (p[10] != 0 || p[11] != 0) return fail(ErrorCode::kBadMagic, "CameraConfig.reserved", base + 10);
    b.frame_duration_us = load_le<std::uint32_t>(p + 12);
    b.exposure_us = load_le<std::uint32_t>(p + 16);
    b.gain_milli = load_le<std::uint32_t>(p + 20);
    b.buffer_count = load_le<std::uint32_t>(p + 24);
    if (!b.has_exposure && b.exposure_us != 0)
        return fail(ErrorCode::kInconsistent, "CameraConfig.exposure_us", base + 16);
    if (!b.has_gain && b.gain_milli != 0)
        return fail(ErrorCode::kInconsistent, "CameraConfig.gain_milli", base + 20);
    return b;
}

}  // namespace

const char* to_string(CameraMsg type) noexcept {
    switch (type) {
        case CameraMsg::kGetInfo: return "get-info";
        case CameraMsg::kValidate: return "validate";
        case CameraMsg::kConfigure: return "configure";
        case CameraMsg::kStart: return "start";
        case CameraMsg::kStop: return "stop";
        case CameraMsg::kSetExposure: return "set-exposure";
        case CameraMsg::kRelease: return "release";
        case CameraMsg::kInfo: return "info";
        case CameraMsg::kValidateReply: return "validate-reply";
        case CameraMsg::kConfigureReply: return "configure-reply";
        case CameraMsg::kAck: return "ack";
        case CameraMsg::kExposureReply: return "exposure-reply";
        case CameraMsg::kFrameReady: return "frame-ready";
        case CameraMsg::kError: return "error";
    }
    return "unknown";
}

// ---- Encoders ---------------------------------------------------------------

std::size_t encode_camera_simple(CameraMsg type, std::span<std::uint8_t> out) noexcept {
    return put_header(out, kCameraHeaderBytes, type, 0);
}

std::size_t encode_camera_config_request(CameraMsg type, const CameraConfigBody& body,
                                         std::span<std::uint8_t> out) noexcept {
    const std::size_t n = put_header(out, kCameraHeaderBytes + kCameraConfigBodyBytes, type, 0);
    if (n != 0) put_body(out.data() + kCameraHeaderBytes, body);
    return n;
}

std::size_t encode_camera_set_exposure(const CameraSetExposure& m, std::span<std::uint8_t> out) noexcept {
    const std::size_t n =
        put_header(out, kCameraSetExposureBytes, CameraMsg::kSetExposure, m.has_gain ? kExposureFlagGain : 0);
    if (n == 0) return 0;
    store_le<std::uint32_t>(out.data() + 4, m.exposure_us);
    store_le<std::uint32_t>(out.data() + 8, m.has_gain ? m.gain_milli : 0U);
    return n;
}

std::size_t encode_camera_release(std::uint32_t buffer_index, std::span<std::uint8_t> out) noexcept {
    const std::size_t n = put_header(out, kCameraReleaseBytes, CameraMsg::kRelease, 0);
    if (n != 0) store_le<std::uint32_t>(out.data() + 4, buffer_index);
    return n;
}

std::size_t encode_camera_info(const CameraInfo& m, std::span<std::uint8_t> out) noexcept {
    const std::size_t n = put_header(out, kCameraInfoBytes, CameraMsg::kInfo, 0);
    if (n == 0) return 0;
    std::uint8_t* p = out.data();
    std::memcpy(p + 4, m.name.data(), std::min(m.name.size(), kSensorNameBytes - 1));
    const std::array<std::uint32_t, 15> words{
        m.max_width_px,          m.max_height_px,  m.min_width_px,   m.min_height_px,
        m.width_step_px,         m.height_step_px, m.format_mask,    m.min_exposure_us,
        m.max_exposure_us,       m.min_gain_milli, m.max_gain_milli, m.min_frame_duration_us,
        m.max_frame_duration_us, m.line_time_ns,   m.max_buffers};
    for (std::size_t i = 0; i < words.size(); ++i) store_le<std::uint32_t>(p + 36 + 4 * i, words[i]);
    return n;
}

std::size_t encode_camera_config_reply(CameraMsg type, const CameraConfigReply& m,
                                       std::span<std::uint8_t> out) noexcept {
    const std::size_t text = std::min(m.notes.size(), kCameraTextMax);
    const std::size_t n =
        put_header(out, kCameraConfigReplyFixedBytes + text, type, m.adjusted ? kReplyFlagAdjusted : 0);
    if (n == 0) return 0;
    std::uint8_t* p = out.data();
    put_body(p + 4, m.config);
    store_le<std::uint32_t>(p + 32, m.stride_bytes);
    store_le<std::uint32_t>(p + 36, m.buffer_size_bytes);
    store_le<std::uint32_t>(p + 40, m.readout_us);
    store_le<std::uint16_t>(p + 44, static_cast<std::uint16_t>(text));
    std::memcpy(p + kCameraConfigReplyFixedBytes, m.notes.data(), text);
    return n;
}

std::size_t encode_camera_ack(const CameraAck& m, std::span<std::uint8_t> out) noexcept {
    const std::size_t n = put_header(out, kCameraAckBytes, CameraMsg::kAck, 0);
    if (n != 0) out[4] = static_cast<std::uint8_t>(m.request);
    return n;
}

std::size_t encode_camera_exposure_reply(const CameraExposureReply& m, std::span<std::uint8_t> out) noexcept {
    const std::size_t n = put_header(out, kCameraExposureReplyBytes, CameraMsg::kExposureReply, 0);
    if (n == 0) return 0;
    store_le<std::uint32_t>(out.data() + 4, m.exposure_us);
    store_le<std::uint32_t>(out.data() + 8, m.gain_milli);
    return n;
}

std::size_t encode_camera_error(const CameraError& m, std::span<std::uint8_t> out) noexcept {
    const std::size_t text = std::min(m.text.size(), kCameraTextMax);
    const std::size_t n = put_header(out, kCameraErrorFixedBytes + text, CameraMsg::kError, 0);
    if (n == 0) return 0;
    out[4] = m.request;
    out[5] = static_cast<std::uint8_t>(m.code);
    store_le<std::uint16_t>(out.data() + 6, static_cast<std::uint16_t>(text));
    std::memcpy(out.data() + kCameraErrorFixedBytes, m.text.data(), text);
    return n;
}

std::size_t encode_camera_frame_ready(const CameraFrameReady& m, std::span<std::uint8_t> out) noexcept {
    const std::size_t n = put_header(out, kCameraFrameReadyBytes, CameraMsg::kFrameReady, 0);
    if (n == 0) return 0;
    std::uint8_t* p = out.data();
    store_le<std::uint32_t>(p + 4, m.buffer_index);
    store_le<std::uint64_t>(p + 8, m.sequence);
    store_le<std::uint64_t>(p + 16, m.start_of_exposure_us);
    store_le<std::uint32_t>(p + 24, m.exposure_us);
    store_le<std::uint32_t>(p + 28, m.gain_milli);
    store_le<std::uint32_t>(p + 32, m.dropped_before);
    store_le<std::uint32_t>(p + 36, m.bytes_used);
    return n;
}

// ---- Decoders ---------------------------------------------------------------

Result<CameraMsg> peek_camera_type(std::span<const std::uint8_t> bytes) noexcept {
    if (bytes.size() < kCameraHeaderBytes) return fail(ErrorCode::kWrongLength, "CameraRecord", 0);
    if (!known_type(bytes[0])) return fail(ErrorCode::kUnknownOpcode, "CameraRecord.type", 0);
    return static_cast<CameraMsg>(bytes[0]);
}

Result<CameraMsg> decode_camera_simple(std::span<const std::uint8_t> bytes) noexcept {
    auto type = peek_camera_type(bytes);
    if (!type) return type;
    if (*type != CameraMsg::kGetInfo && *type != CameraMsg::kStart && *type != CameraMsg::kStop)
        return fail(ErrorCode::kUnknownOpcode, "CameraRecord.type", 0);
    if (auto e = check_header(bytes, *type, kCameraHeaderBytes, "CameraRecord")) return *e;
    return *type;
}

Result<CameraConfigBody> decode_camera_config_request(std::span<const std::uint8_t> bytes) noexcept {
    if (bytes.empty() || (bytes[0] != static_cast<std::uint8_t>(CameraMsg::kValidate) &&
                          bytes[0] != static_cast<std::uint8_t>(CameraMsg::kConfigure)))
        return fail(bytes.empty() ? ErrorCode::kWrongLength : ErrorCode::kUnknownOpcode,
                    "CameraConfigRequest", 0);
    if (auto e = check_header(bytes, static_cast<CameraMsg>(bytes[0]),
                              kCameraHeaderBytes + kCameraConfigBodyBytes, "CameraConfigRequest"))
        return *e;
    return get_body(bytes.data() + kCameraHeaderBytes, kCameraHeaderBytes);
}

Result<CameraSetExposure> decode_camera_set_exposure(std::span<const std::uint8_t> bytes) noexcept {
    if (auto e = check_header(bytes, CameraMsg::kSetExposure, kCameraSetExposureBytes, "CameraSetExposure",
                              kExposureFlagGain))
        return *e;
    CameraSetExposure m;
    m.has_gain = (bytes[1] & kExposureFlagGain) != 0;
    m.exposure_us = load_le<std::uint32_t>(bytes.data() + 4);
    m.gain_milli = load_le<std::uint32_t>(bytes.data() + 8);
    if (!m.has_gain && m.gain_milli != 0)
        return fail(ErrorCode::kInconsistent, "CameraSetExposure.gain_milli", 8);
    return m;
}

Result<std::uint32_t> decode_camera_release(std::span<const std::uint8_t> bytes) noexcept {
    if (auto e = check_header(bytes, CameraMsg::kRelease, kCameraReleaseBytes, "CameraRelease")) return *e;
    return load_le<std::uint32_t>(bytes.data() + 4);
}

Result<CameraInfo> decode_camera_info(std::span<const std::uint8_t> bytes) {
    if (auto e = check_header(bytes, CameraMsg::kInfo, kCameraInfoBytes, "CameraInfo")) return *e;
    const std::uint8_t* p = bytes.data();
    const auto* name = reinterpret_cast<const char*>(p + 4);
    const std::size_t name_len = strnlen(name, kSensorNameBytes);
    if (name_len == kSensorNameBytes) return fail(ErrorCode::kFieldOutOfRange, "CameraInfo.name", 4);
    for (std::size_t i = name_len; i < kSensorNameBytes; ++i)
        if (p[4 + i] != 0) return fail(ErrorCode::kBadMagic, "CameraInfo.name", 4 + i);
    CameraInfo m;
    m.name.assign(name, name_len);
    std::array<std::uint32_t*, 15> words{
        &m.max_width_px,          &m.max_height_px,  &m.min_width_px,   &m.min_height_px,
        &m.width_step_px,         &m.height_step_px, &m.format_mask,    &m.min_exposure_us,
        &m.max_exposure_us,       &m.min_gain_milli, &m.max_gain_milli, &m.min_frame_duration_us,
        &m.max_frame_duration_us, &m.line_time_ns,   &m.max_buffers};
    for (std::size_t i = 0; i < words.size(); ++i) *words[i] = load_le<std::uint32_t>(p + 36 + 4 * i);
    return m;
}

Result<CameraConfigReply> decode_camera_config_reply(std::span<const std::uint8_t> bytes) {
    if (bytes.empty() || (bytes[0] != static_cast<std::uint8_t>(CameraMsg::kValidateReply) &&
                          bytes[0] != static_cast<std::uint8_t>(CameraMsg::kConfigureReply)))
        return fail(bytes.empty() ? ErrorCode::kWrongLength : ErrorCode::kUnknownOpcode, "CameraConfigReply",
                    0);
    if (auto e = check_header(bytes, static_cast<CameraMsg>(bytes[0]), kCameraConfigReplyFixedBytes,
                              "CameraConfigReply", kReplyFlagAdjusted, /*at_least=*/true))
        return *e;
    const std::uint8_t* p = bytes.data();
    auto body = get_body(p + 4, 4);
    if (!body) return body.error();
    CameraConfigReply m;
    m.adjusted = (p[1] & kReplyFlagAdjusted) != 0;
    m.config = *body;
    m.stride_bytes = load_le<std::uint32_t>(p + 32);
    m.buffer_size_bytes = load_le<std::uint32_t>(p + 36);
    m.readout_us = load_le<std::uint32_t>(p + 40);
    const auto text = load_le<std::uint16_t>(p + 44);
    if (p[46] != 0 || p[47] != 0) return fail(ErrorCode::kBadMagic, "CameraConfigReply.reserved", 46);
    if (text > kCameraTextMax) return fail(ErrorCode::kFieldOutOfRange, "CameraConfigReply.notes_length", 44);
    if (bytes.size() != kCameraConfigReplyFixedBytes + text)
        return fail(ErrorCode::kWrongLength, "CameraConfigReply.notes", kCameraConfigReplyFixedBytes);
    m.notes.assign(reinterpret_cast<const char*>(p) + kCameraConfigReplyFixedBytes, text);
    return m;
}

Result<CameraAck> decode_camera_ack(std::span<const std::uint8_t> bytes) noexcept {
    if (auto e = check_header(bytes, CameraMsg::kAck, kCameraAckBytes, "CameraAck")) return *e;
    if (!known_type(bytes[4]) || (bytes[4] & 0x80) != 0)
        return fail(ErrorCode::kFieldOutOfRange, "CameraAck.request", 4);
    if (bytes[5] != 0 || bytes[6] != 0 || bytes[7] != 0)
        return fail(ErrorCode::kBadMagic, "CameraAck.reserved", 5);
    return CameraAck{static_cast<CameraMsg>(bytes[4])};
}

Result<CameraExposureReply> decode_camera_exposure_reply(std::span<const std::uint8_t> bytes) noexcept {
    if (auto e =
            check_header(bytes, CameraMsg::kExposureReply, kCameraExposureReplyBytes, "CameraExposureReply"))
        return *e;
    return CameraExposureReply{load_le<std::uint32_t>(bytes.data() + 4),
                               load_le<std::uint32_t>(bytes.data() + 8)};
}

Result<CameraError> decode_camera_error(std::span<const std::uint8_t> bytes) {
    if (auto e = check_header(bytes, CameraMsg::kError, kCameraErrorFixedBytes, "CameraError", 0, true))
        return *e;
    if (bytes[5] < 1 || bytes[5] > 4) return fail(ErrorCode::kFieldOutOfRange, "CameraError.code", 5);
    const auto text = load_le<std::uint16_t>(bytes.data() + 6);
    if (text > kCameraTextMax) return fail(ErrorCode::kFieldOutOfRange, "CameraError.text_length", 6);
    if (bytes.size() != kCameraErrorFixedBytes + text)
        return fail(ErrorCode::kWrongLength, "CameraError.text", kCameraErrorFixedBytes);
    CameraError m;
    m.request = bytes[4];
    m.code = static_cast<CameraErrorCode>(bytes[5]);
    m.text.assign(reinterpret_cast<const char*>(bytes.data()) + kCameraErrorFixedBytes, text);
    return m;
}

Result<CameraFrameReady> decode_camera_frame_ready(std::span<const std::uint8_t> bytes) noexcept {
    if (auto e = check_header(bytes, CameraMsg::kFrameReady, kCameraFrameReadyBytes, "CameraFrameReady"))
        return *e;
    const std::uint8_t* p = bytes.data();
    CameraFrameReady m;
    m.buffer_index = load_le<std::uint32_t>(p + 4);
    m.sequence = load_le<std::uint64_t>(p + 8);
    m.start_of_exposure_us = load_le<std::uint64_t>(p + 16);
    m.exposure_us = load_le<std::uint32_t>(p + 24);
    m.gain_milli = load_le<std::uint32_t>(p + 28);
    m.dropped_before = load_le<std::uint32_t>(p + 32);
    m.bytes_used = load_le<std::uint32_t>(p + 36);
    return m;
}

}  // namespace emask::protocol::sim
