#include "emask/protocol/canopen/sdo.hpp"

#include <algorithm>
#include <array>
#include <type_traits>

#include "emask/protocol/bytes.hpp"
#include "emask/protocol/canopen/cob_id.hpp"

namespace emask::protocol::canopen {
namespace {

using Payload = std::array<std::uint8_t, kSdoFrameLength>;

constexpr std::size_t kCommandOffset = kCanDataOffset;
constexpr std::size_t kDataOffset = kCanDataOffset + 4;

// Command specifier values of byte 0 bits 7..5.
namespace ccs {
constexpr std::uint8_t kDownloadSegment = 0;
constexpr std::uint8_t kInitiateDownload = 1;
constexpr std::uint8_t kInitiateUpload = 2;
constexpr std::uint8_t kUploadSegment = 3;
}  // namespace ccs
namespace scs {
constexpr std::uint8_t kUploadSegment = 0;
constexpr std::uint8_t kDownloadSegment = 1;
constexpr std::uint8_t kInitiateUpload = 2;
constexpr std::uint8_t kInitiateDownload = 3;
}  // namespace scs
constexpr std::uint8_t kAbortCs = 4;

constexpr std::uint8_t command(std::uint8_t cs) noexcept { return static_cast<std::uint8_t>(cs << 5); }
constexpr std::uint8_t toggle_bit(bool t) noexcept { return t ? 0x10 : 0x00; }

void put_mux(Payload& p, std::uint16_t index, std::uint8_t sub) noexcept {
    store_le<std::uint16_t>(p.data() + 1, index);
    p[3] = sub;
}

Result<Payload> encode_initiate(std::uint8_t cs, const SdoInitiate& m) noexcept {
    Payload p{};
    std::uint8_t cmd = command(cs);
    if (m.expedited) {
        if (m.size_indicated) {
            if (m.size < 1 || m.size > kSdoExpeditedMax) {
                return fail(ErrorCode::kFieldOutOfRange, "SdoInitiate.size", kCommandOffset);
            }
            cmd = static_cast<std::uint8_t>(cmd | ((kSdoExpeditedMax - m.size) << 2) | 0x03);
        } else {
            if (m.size != kSdoExpeditedMax) {
                return fail(ErrorCode::kFieldOutOfRange, "SdoInitiate.size", kCommandOffset);
            }
            cmd = static_cast<std::uint8_t>(cmd | 0x02);
        }
        std::copy_n(m.data.begin(), m.size, p.begin() + 4);
    } else if (m.size_indicated) {
        cmd = static_cast<std::uint8_t>(cmd | 0x01);
        store_le<std::uint32_t>(p.data() + 4, m.size);
    } else if (m.size != 0) {
        return fail(ErrorCode::kInconsistent, "SdoInitiate.size", kDataOffset);
    }
    p[0] = cmd;
    put_mux(p, m.index, m.sub);
    return p;
}

Result<Payload> encode_segment(std::uint8_t cs, const SdoSegment& m) noexcept {
    if (m.length > kSdoSegmentMax)
        return fail(ErrorCode::kFieldOutOfRange, "SdoSegment.length", kCommandOffset);
    Payload p{};
    p[0] = static_cast<std::uint8_t>(command(cs) | toggle_bit(m.toggle) | ((kSdoSegmentMax - m.length) << 1) |
                                     (m.last ? 0x01 : 0x00));
    std::copy_n(m.data.begin(), m.length, p.begin() + 1);
    return p;
}

Result<Payload> encode_abort(const SdoAbort& m) noexcept {
    if (m.code == SdoAbortCode::kNone) return fail(ErrorCode::kFieldOutOfRange, "SdoAbort.code", kDataOffset);
    Payload p{};
    p[0] = command(kAbortCs);
    put_mux(p, m.index, m.sub);
    store_le<std::uint32_t>(p.data() + 4, to_u32(m.code));
    return p;
}

Payload encode_mux_only(std::uint8_t cmd, std::uint16_t index, std::uint8_t sub) noexcept {
    Payload p{};
    p[0] = cmd;
    put_mux(p, index, sub);
    return p;
}

Payload encode_toggle_only(std::uint8_t cs, bool toggle) noexcept {
    Payload p{};
    p[0] = static_cast<std::uint8_t>(command(cs) | toggle_bit(toggle));
    return p;
}

Result<CanFrame> to_frame(CobFunction function, std::uint8_t node, const Result<Payload>& payload) noexcept {
    if (!is_valid_node_id(node)) return fail(ErrorCode::kFieldOutOfRange, "Sdo.node", kCanIdOffset);
    if (!payload) return payload.error();
    return make_frame(base_id(function) + node, *payload);
}

// ---- decoding ----

Result<ByteSpan> check_sdo_frame(const CanFrame& frame, CobFunction function, std::uint8_t node) noexcept {
    auto id = check_frame(frame);
    if (!id) return id.error();
    if (!is_valid_node_id(node)) return fail(ErrorCode::kFieldOutOfRange, "Sdo.node", kCanIdOffset);
    if (*id != base_id(function) + node) return fail(ErrorCode::kFieldOutOfRange, "Sdo.cob_id", kCanIdOffset);
    if (frame.len != kSdoFrameLength) return fail(ErrorCode::kWrongLength, "Sdo.len", kCanLenOffset);
    return frame.payload();
}

DecodeError reserved_error() noexcept {
    return fail(ErrorCode::kBadMagic, "Sdo.command.reserved", kCommandOffset);
}

std::uint16_t mux_index(ByteSpan p) noexcept { return load_le<std::uint16_t>(p.data() + 1); }

Result<SdoInitiate> decode_initiate(ByteSpan p) noexcept {
    const std::uint8_t cmd = p[0];
    if (cmd & 0x10) return reserved_error();
    SdoInitiate m;
    m.index = mux_index(p);
    m.sub = p[3];
    m.expedited = (cmd & 0x02) != 0;
    m.size_indicated = (cmd & 0x01) != 0;
    const unsigned n = (cmd >> 2) & 0x03;
    if (n != 0 && !(m.expedited && m.size_indicated)) {
        return fail(ErrorCode::kInconsistent, "SdoInitiate.n", kCommandOffset);
    }
    if (m.expedited) {
        m.size = m.size_indicated ? kSdoExpeditedMax - n : kSdoExpeditedMax;
        std::copy_n(p.begin() + 4, m.size, m.data.begin());
    } else if (m.size_indicated) {
        m.size = load_le<std::uint32_t>(p.data() + 4);
    }
    return m;
}

SdoSegment decode_segment(ByteSpan p) noexcept {
    const std::uint8_t cmd = p[0];
    SdoSegment m;
    m.toggle = (cmd & 0x10) != 0;
    m.last = (cmd & 0x01) != 0;
    m.length = static_cast<std::uint8_t>(kSdoSegmentMax - ((cmd >> 1) & 0x07));
    std::copy_n(p.begin() + 1, m.length, m.data.begin());
    return m;
}

Result<SdoAbort> decode_abort(ByteSpan p) noexcept {
    if (p[0] & 0x1F) return reserved_error();
    SdoAbort m;
    m.index = mux_index(p);
    m.sub = p[3];
    m.code = static_cast<SdoAbortCode>(load_le<std::uint32_t>(p.data() + 4));
    if (m.code == SdoAbortCode::kNone) return fail(ErrorCode::kFieldOutOfRange, "SdoAbort.code", kDataOffset);
    return m;
}

template <typename Variant, typename T>
Result<Variant> lift(Result<T> r) noexcept {
    if (!r) return r.error();
    return Variant{*r};
}

}  // namespace

Result<CanFrame> encode_sdo_request(std::uint8_t node, const SdoRequest& request) noexcept {
    const Result<Payload> payload = std::visit(
        [](const auto& m) -> Result<Payload> {
            using T = std::decay_t<decltype(m)>;
            if constexpr (std::is_same_v<T, SdoInitiate>) {
                return encode_initiate(ccs::kInitiateDownload, m);
            } else if constexpr (std::is_same_v<T, SdoSegment>) {
                return encode_segment(ccs::kDownloadSegment, m);
            } else if constexpr (std::is_same_v<T, SdoInitiateUploadRequest>) {
                return encode_mux_only(command(ccs::kInitiateUpload), m.index, m.sub);
            } else if constexpr (std::is_same_v<T, SdoUploadSegmentRequest>) {
                return encode_toggle_only(ccs::kUploadSegment, m.toggle);
            } else {
                return encode_abort(m);
            }
        },
        request);
    return to_frame(CobFunction::kSdoRequest, node, payload);
}

Result<CanFrame> encode_sdo_response(std::uint8_t node, const SdoResponse& response) noexcept {
    const Result<Payload> payload = std::visit(
        [](const auto& m) -> Result<Payload> {
            using T = std::decay_t<decltype(m)>;
            if constexpr (std::is_same_v<T, SdoInitiateDownloadResponse>) {
                return encode_mux_only(command(scs::kInitiateDownload), m.index, m.sub);
            } else if constexpr (std::is_same_v<T, SdoDownloadSegmentResponse>) {
                return encode_toggle_only(scs::kDownloadSegment, m.toggle);
            } else if constexpr (std::is_same_v<T, SdoInitiate>) {
                return encode_initiate(scs::kInitiateUpload, m);
            } else if constexpr (std::is_same_v<T, SdoSegment>) {
                return encode_segment(scs::kUploadSegment, m);
            } else {
                return encode_abort(m);
            }
        },
        response);
    return to_frame(CobFunction::kSdoResponse, node, payload);
}

Result<SdoRequest> decode_sdo_request(const CanFrame& frame, std::uint8_t node) noexcept {
    auto checked = check_sdo_frame(frame, CobFunction::kSdoRequest, node);
    if (!checked) return checked.error();
    const ByteSpan p = *checked;
    switch (p[0] >> 5) {
        case ccs::kInitiateDownload: return lift<SdoRequest>(decode_initiate(p));
        case ccs::kDownloadSegment: return SdoRequest{decode_segment(p)};
        case ccs::kInitiateUpload:
            if (p[0] & 0x1F) return reserved_error();
            return SdoRequest{SdoInitiateUploadRequest{mux_index(p), p[3]}};
        case ccs::kUploadSegment:
            if (p[0] & 0x0F) return reserved_error();
            return SdoRequest{SdoUploadSegmentRequest{(p[0] & 0x10) != 0}};
        case kAbortCs: return lift<SdoRequest>(decode_abort(p));
        default: break;
    }
    return fail(ErrorCode::kUnknownOpcode, "Sdo.command", kCommandOffset);
}

Result<SdoResponse> decode_sdo_response(const CanFrame& frame, std::uint8_t node) noexcept {
    auto checked = check_sdo_frame(frame, CobFunction::kSdoResponse, node);
    if (!checked) return checked.error();
    const ByteSpan p = *checked;
    switch (p[0] >> 5) {
        case scs::kInitiateDownload:
            if (p[0] & 0x1F) return reserved_error();
            return SdoResponse{SdoInitiateDownloadResponse{mux_index(p), p[3]}};
        case scs::kDownloadSegment:
            if (p[0] & 0x0F) return reserved_error();
            return SdoResponse{SdoDownloadSegmentResponse{(p[0] & 0x10) != 0}};
        case scs::kInitiateUpload: return lift<SdoResponse>(decode_initiate(p));
        case scs::kUploadSegment: return SdoResponse{decode_segment(p)};
        case kAbortCs: return lift<SdoResponse>(decode_abort(p));
        default: break;
    }
    return fail(ErrorCode::kUnknownOpcode, "Sdo.command", kCommandOffset);
}

}  // namespace emask::protocol::canopen
