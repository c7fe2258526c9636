// The simgpio wire format: the records on the virtual GPIO chip's socket
// after the Hello/Welcome handshake (service kGpio; docs/sim/gpio.md).
//
// It mirrors the GPIO character device (uAPI v1) closely enough that the
// simgpio backend behaves like libgpiod: a chip has a name, a label and
// lines; each line has a name and, while requested, a consumer; a request is
// exclusive; edge events carry a CLOCK_MONOTONIC timestamp taken when the
// level changed. Every record is one SOCK_SEQPACKET message with a fixed,
// little-endian layout that starts with the same 8-byte header:
//
//   byte 0     type (GpioMessageType)
//   byte 1     0 (reserved)
//   bytes 2-3  line offset, u16 (0 where a record names no line; 0xFFFF in a
//              LineRequest = "by name")
//   bytes 4-7  request id, u32: chosen by the client, echoed by the reply,
//              so replies can be matched; in an EdgeEvent, the sequence
//              number of the event on that request (1, 2, ...)
//
// Values on the wire are *physical* levels (true = high). active_low is
// applied by the client, so the simulator's world only ever sees levels.
// Text fields are 32 bytes, NUL-padded, at most 31 printable ASCII bytes,
// like the kernel's name/label/consumer fields.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <variant>

#include "emask/protocol/error.hpp"

namespace emask::protocol::sim {

enum class GpioMessageType : std::uint8_t {
    // client -> simulator
    kChipInfoRequest = 0x01,
    kLineInfoRequest = 0x02,
    kLineRequest = 0x03,
    kSetValue = 0x04,
    kGetValue = 0x05,
    kRelease = 0x06,
    // simulator -> client
    kChipInfoReply = 0x81,
    kLineInfoReply = 0x82,
    kLineReply = 0x83,
    kSetReply = 0x84,
    kGetReply = 0x85,
    kReleaseReply = 0x86,
    kEdgeEvent = 0x90,
};
const char* to_string(GpioMessageType type) noexcept;  // "chip-info-request", ...

// The result carried by every reply.
enum class GpioStatus : std::uint8_t {
    kOk = 0,
    kNotFound = 1,  // no line with that offset or name
    kBusy = 2,      // already requested (the reply's text names the holder's consumer)
    kInvalid = 3,   // a request the chip refuses (the text says why), an unknown handle,
                    // set() on an input
};
const char* to_string(GpioStatus status) noexcept;  // "ok", "not-found", "busy", "invalid"

enum class GpioWireBias : std::uint8_t { kAsIs = 0, kDisabled = 1, kPullUp = 2, kPullDown = 3 };
// Physical edges, numbered as the uAPI v1 GPIOEVENT_EVENT_* constants.
enum class GpioWireEdge : std::uint8_t { kRising = 1, kFalling = 2 };

inline constexpr std::size_t kGpioHeaderBytes = 8;
inline constexpr std::size_t kGpioTextBytes = 32;  // field size; text is at most 31 bytes
inline constexpr std::size_t kGpioTextMax = kGpioTextBytes - 1;
inline constexpr std::size_t kGpioReasonBytes = 64;  // LineReply.text; at most 63 bytes
inline constexpr std::uint16_t kGpioOffsetByName = 0xFFFF;
inline constexpr std::size_t kGpioMaxRecordBytes = 128;  // no record is longer

// ---- Messages (sizes are the exact record lengths) ------------------------

// 8 bytes.
struct GpioChipInfoRequest {
    std::uint32_t request_id = 0;
};
// 76 bytes: header | name[32] | label[32] | line_count u32.
struct GpioChipInfoReply {
    std::uint32_t request_id = 0;
    std::string name;   // e.g. "simgpio0" (as gpiodetect shows it)
    std::string label;  // e.g. "emask-sim"
    std::uint32_t line_count = 0;
};
// 8 bytes (the offset in the header).
struct GpioLineInfoRequest {
    std::uint32_t request_id = 0;
    std::uint16_t offset = 0;
};
// 76 bytes: header | status u8 | flags u8 | bias u8 | 0 u8 | name[32] | consumer[32].
// flags: bit0 used, bit1 output, bit2 active_low, bit3 edge events.
struct GpioLineInfoReply {
    std::uint32_t request_id = 0;
    std::uint16_t offset = 0;
    GpioStatus status = GpioStatus::kOk;  // kNotFound: no such offset
    bool used = false;
    bool output = false;
    bool active_low = false;
    bool edge_events = false;
    GpioWireBias bias = GpioWireBias::kAsIs;
    std::string name;      // empty for an unnamed line
    std::string consumer;  // empty when not used
};
// 76 bytes: header | flags u8 | bias u8 | 0 u16 | name[32] | consumer[32].
// flags: bit0 output, bit1 edge events (inputs), bit2 active_low
// (informational: values stay physical), bit3 initial level high (outputs).
struct GpioLineRequest {
    std::uint32_t request_id = 0;
    std::uint16_t offset = kGpioOffsetByName;  // kGpioOffsetByName: find the line by `name`
    std::string name;                          // used only when offset == kGpioOffsetByName
    bool output = false;
    bool edge_events = false;
    bool active_low = false;
    bool initial_high = false;
    GpioWireBias bias = GpioWireBias::kAsIs;
    std::string consumer;
};
// 80 bytes: header | status u8 | level u8 | 0 u16 | handle u32 | text[64].
struct GpioLineReply {
    std::uint32_t request_id = 0;
    std::uint16_t offset = 0;  // the resolved offset (0 when not found)
    GpioStatus status = GpioStatus::kOk;
    bool level_high = false;   // the physical level right after the request
    std::uint32_t handle = 0;  // names the request in Set/Get/Release; 0 when refused
    std::string text;          // kBusy: the holder's consumer; other errors: why
};
// 16 bytes: header | handle u32 | level u8 | 0 u8 x3.
struct GpioSetValue {
    std::uint32_t request_id = 0;
    std::uint16_t offset = 0;
    std::uint32_t handle = 0;
    bool level_high = false;
};
// 12 bytes: header | handle u32.
struct GpioGetValue {
    std::uint32_t request_id = 0;
    std::uint16_t offset = 0;
    std::uint32_t handle = 0;
};
// 12 bytes: header | handle u32.
struct GpioRelease {
    std::uint32_t request_id = 0;
    std::uint16_t offset = 0;
    std::uint32_t handle = 0;
};
// SetReply, GetReply and ReleaseReply, 12 bytes: header | status u8 | level u8 | 0 u16.
struct GpioValueReply {
    GpioMessageType type = GpioMessageType::kGetReply;  // kSetReply, kGetReply or kReleaseReply
    std::uint32_t request_id = 0;
    std::uint16_t offset = 0;
    GpioStatus status = GpioStatus::kOk;
    bool level_high = false;  // the physical level now (0 in a ReleaseReply)
};
// 24 bytes: header (request id = sequence) | edge u8 | 0 u8 x3 | 0 u32 | timestamp_us u64.
struct GpioEdgeEvent {
    std::uint32_t sequence = 0;  // per request, from 1; a gap means events were dropped
    std::uint16_t offset = 0;
    GpioWireEdge edge = GpioWireEdge::kRising;
    std::uint64_t timestamp_us = 0;  // CLOCK_MONOTONIC, when the level changed
};

inline constexpr std::size_t kGpioChipInfoRequestBytes = 8;
inline constexpr std::size_t kGpioChipInfoReplyBytes = 76;
inline constexpr std::size_t kGpioLineInfoRequestBytes = 8;
inline constexpr std::size_t kGpioLineInfoReplyBytes = 76;
inline constexpr std::size_t kGpioLineRequestBytes = 76;
inline constexpr std::size_t kGpioLineReplyBytes = 80;
inline constexpr std::size_t kGpioSetValueBytes = 16;
inline constexpr std::size_t kGpioGetValueBytes = 12;
inline constexpr std::size_t kGpioReleaseBytes = 12;
inline constexpr std::size_t kGpioValueReplyBytes = 12;
inline constexpr std::size_t kGpioEdgeEventBytes = 24;

// ---- Encoding ----------------------------------------------------------------
// Encoders do not fail. Text longer than its field holds is cut (at 31 or 63
// bytes), as the kernel cuts a long consumer; callers that must not lose text
// (line names) check lengths first.

std::array<std::uint8_t, kGpioChipInfoRequestBytes> encode_gpio(const GpioChipInfoRequest& m) noexcept;
std::array<std::uint8_t, kGpioChipInfoReplyBytes> encode_gpio(const GpioChipInfoReply& m) noexcept;
std::array<std::uint8_t, kGpioLineInfoRequestBytes> encode_gpio(const GpioLineInfoRequest& m) noexcept;
std::array<std::uint8_t, kGpioLineInfoReplyBytes> encode_gpio(const GpioLineInfoReply& m) noexcept;
std::array<std::uint8_t, kGpioLineRequestBytes> encode_gpio(const GpioLineRequest& m) noexcept;
std::array<std::uint8_t, kGpioLineReplyBytes> encode_gpio(const GpioLineReply& m) noexcept;
std::array<std::uint8_t, kGpioSetValueBytes> encode_gpio(const GpioSetValue& m) noexcept;
std::array<std::uint8_t, kGpioGetValueBytes> encode_gpio(const GpioGetValue& m) noexcept;
std::array<std::uint8_t, kGpioReleaseBytes> encode_gpio(const GpioRelease& m) noexcept;
std::array<std::uint8_t, kGpioValueReplyBytes> encode_gpio(const GpioValueReply& m) noexcept;
std::array<std::uint8_t, kGpioEdgeEventBytes> encode_gpio(const GpioEdgeEvent& m) noexcept;

// ---- Decoding ----------------------------------------------------------------

using GpioMessage = std::variant<GpioChipInfoRequest, GpioChipInfoReply, GpioLineInfoRequest,
                                 GpioLineInfoReply, GpioLineRequest, GpioLineReply, GpioSetValue,
                                 GpioGetValue, GpioRelease, GpioValueReply, GpioEdgeEvent>;

// Any one record. Errors: kWrongLength (empty, or not the exact length of
// its type; field "GpioMessage" or the type's name); kUnknownOpcode (type
// byte); kBadMagic (a reserved byte or bit that is not zero, or text padding
// after the terminating NUL that is not zero); kFieldOutOfRange (status,
// bias or edge outside its enum, a text field without a NUL or with a
// non-printable byte, a header offset where the type allows only 0).
// Text fields allocate; Set/Get/Value/Edge records do not.
Result<GpioMessage> decode_gpio_message(std::span<const std::uint8_t> bytes);

// The type byte of a record, without decoding the rest (nullopt-like: 0 when empty).
inline std::uint8_t gpio_record_type(std::span<const std::uint8_t> bytes) noexcept {
    return bytes.empty() ? 0 : bytes[0];
}

}  // namespace emask::protocol::sim
