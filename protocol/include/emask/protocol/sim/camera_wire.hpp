// The simcam records: what the virtual camera and the drivers' simcam:PATH
// backend say to each other after the Hello/Welcome handshake (service
// kCamera). Byte layouts are in docs/sim/camera.md; every record is one
// SOCK_SEQPACKET message, little-endian, starting with a 4-byte header:
//
//   type u8 | flags u8 (per type, else 0) | 0 u16
//
// Client -> sim                         Sim -> client
//   0x01 GetInfo                          0x81 Info
//   0x02 Validate   (ConfigBody)          0x82 ConfigReply (validated)
//   0x03 Configure  (ConfigBody)          0x83 ConfigReply (applied) + buffer_count fds
//   0x04 Start                            0x84 Ack (for Start, Stop)
//   0x05 Stop                             0x85 ExposureReply
//   0x06 SetExposure                      0x86 FrameReady
//   0x07 Release (buffer index)           0x8f Error (for any request)
//
// The frame buffers are memfd shared memory: the Configure reply carries one
// file descriptor per buffer in SCM_RIGHTS ancillary data, in index order
// (the I/O code does that; these codecs carry only indices and sizes). The
// client maps them read-only. A buffer belongs to the sim until a FrameReady
// names it, then to the client until its Release.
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

enum class CameraMsg : std::uint8_t {
    kGetInfo = 0x01,
    kValidate = 0x02,
    kConfigure = 0x03,
    kStart = 0x04,
    kStop = 0x05,
    kSetExposure = 0x06,
    kRelease = 0x07,
    kInfo = 0x81,
    kValidateReply = 0x82,
    kConfigureReply = 0x83,
    kAck = 0x84,
    kExposureReply = 0x85,
    kFrameReady = 0x86,
    kError = 0x8f,
};
const char* to_string(CameraMsg type) noexcept;  // "get-info", "frame-ready", ...

// Pixel formats the simulated sensor can deliver (wire codes).
enum class SimPixelFormat : std::uint8_t {
    kMono8 = 1,   // 8-bit luma, one byte per pixel
    kRgb888 = 2,  // bytes R, G, B
};
inline constexpr std::uint32_t kFormatBitMono8 = 1U << 1;   // Info.format_mask: bit = wire code
inline constexpr std::uint32_t kFormatBitRgb888 = 1U << 2;  // ditto

// Gain on the wire: a multiplier in thousandths (1000 = unity).
inline constexpr std::uint32_t kGainQuantumMilli = 1000;

inline constexpr std::size_t kCameraHeaderBytes = 4;
inline constexpr std::size_t kSensorNameBytes = 32;
inline constexpr std::size_t kCameraTextMax = 480;  // ConfigReply notes, Error text
inline constexpr std::uint32_t kCameraMaxBuffers = 32;

// Request body of Validate and Configure, and the adjusted copy in ConfigReply.
struct CameraConfigBody {
    std::uint32_t width_px = 0;   // 0: the sensor's default (full) size
    std::uint32_t height_px = 0;  // 0: the sensor's default (full) size
    SimPixelFormat format = SimPixelFormat::kMono8;
    bool has_exposure = false;            // false: the sensor's default exposure
    bool has_gain = false;                // false: the sensor's default gain
    std::uint32_t frame_duration_us = 0;  // 0: the sensor's default
    std::uint32_t exposure_us = 0;        // meaningful when has_exposure
    std::uint32_t gain_milli = 0;         // meaningful when has_gain; 1000 = unity
    std::uint32_t buffer_count = 0;
    friend bool operator==(const CameraConfigBody&, const CameraConfigBody&) = default;
};

struct CameraInfo {
    std::string name;  // at most kSensorNameBytes - 1 bytes on the wire
    std::uint32_t max_width_px = 0;
    std::uint32_t max_height_px = 0;
    std::uint32_t min_width_px = 0;
    std::uint32_t min_height_px = 0;
    std::uint32_t width_step_px = 0;
    std::uint32_t height_step_px = 0;
    std::uint32_t format_mask = 0;  // kFormatBit*
    std::uint32_t min_exposure_us = 0;
    std::uint32_t max_exposure_us = 0;  // at the longest frame duration
    std::uint32_t min_gain_milli = 0;
    std::uint32_t max_gain_milli = 0;
    std::uint32_t min_frame_duration_us = 0;  // at the full size
    std::uint32_t max_frame_duration_us = 0;
    std::uint32_t line_time_ns = 0;  // readout time per row
    std::uint32_t max_buffers = 0;
    friend bool operator==(const CameraInfo&, const CameraInfo&) = default;
};

struct CameraConfigReply {
    bool adjusted = false;  // the request was changed (flags bit 0)
    CameraConfigBody config;
    std::uint32_t stride_bytes = 0;
    std::uint32_t buffer_size_bytes = 0;  // every buffer's size (memfd size may be page-rounded up)
    std::uint32_t readout_us = 0;         // sensor readout time at this height
    std::string notes;                    // '\n'-separated explanations, <= kCameraTextMax bytes
    friend bool operator==(const CameraConfigReply&, const CameraConfigReply&) = default;
};

struct CameraSetExposure {
    std::uint32_t exposure_us = 0;
    bool has_gain = false;  // flags bit 0
    std::uint32_t gain_milli = 0;
    friend bool operator==(const CameraSetExposure&, const CameraSetExposure&) = default;
};

struct CameraExposureReply {
    std::uint32_t exposure_us = 0;  // what later frames will use
    std::uint32_t gain_milli = 0;
    friend bool operator==(const CameraExposureReply&, const CameraExposureReply&) = default;
};

struct CameraAck {
    CameraMsg request = CameraMsg::kStart;  // which request this answers
    friend bool operator==(const CameraAck&, const CameraAck&) = default;
};

// Why a request failed (Error.code).
enum class CameraErrorCode : std::uint8_t {
    kBadRequest = 1,  // malformed or unknown record
    kBadState = 2,    // e.g. Start before Configure
    kInvalid = 3,     // a value the sensor cannot do at all (e.g. bad buffer index)
    kInternal = 4,    // the simulator failed (memfd, renderer); text says what
};

struct CameraError {
    std::uint8_t request = 0;  // the request type byte that failed (raw: it may be unknown)
    CameraErrorCode code = CameraErrorCode::kBadRequest;
    std::string text;  // <= kCameraTextMax bytes
    friend bool operator==(const CameraError&, const CameraError&) = default;
};

struct CameraFrameReady {
    std::uint32_t buffer_index = 0;
    std::uint64_t sequence = 0;              // the sensor's frame counter, from 0 at each Start
    std::uint64_t start_of_exposure_us = 0;  // CLOCK_MONOTONIC, as reported (faults may jitter it)
    std::uint32_t exposure_us = 0;           // used for this frame
    std::uint32_t gain_milli = 0;            // used for this frame
    std::uint32_t dropped_before = 0;        // frames the sensor made but did not deliver since the last
    std::uint32_t bytes_used = 0;            // stride × height
    friend bool operator==(const CameraFrameReady&, const CameraFrameReady&) = default;
};

inline constexpr std::size_t kCameraConfigBodyBytes = 28;
inline constexpr std::size_t kCameraInfoBytes = kCameraHeaderBytes + kSensorNameBytes + 15 * 4;
inline constexpr std::size_t kCameraConfigReplyFixedBytes = kCameraHeaderBytes + kCameraConfigBodyBytes + 16;
inline constexpr std::size_t kCameraSetExposureBytes = 12;
inline constexpr std::size_t kCameraExposureReplyBytes = 12;
inline constexpr std::size_t kCameraAckBytes = 8;
inline constexpr std::size_t kCameraErrorFixedBytes = 8;
inline constexpr std::size_t kCameraFrameReadyBytes = 40;
inline constexpr std::size_t kCameraReleaseBytes = 8;
inline constexpr std::size_t kCameraMaxRecordBytes = kCameraConfigReplyFixedBytes + kCameraTextMax;

// A byte buffer big enough for any record.
using CameraRecord = std::array<std::uint8_t, kCameraMaxRecordBytes>;

// ---- Encoders: write into `out` and return the record length (0 if `out` is too small).

std::size_t encode_camera_simple(CameraMsg type,
                                 std::span<std::uint8_t> out) noexcept;  // GetInfo, Start, Stop
std::size_t encode_camera_config_request(CameraMsg type, const CameraConfigBody& body,
                                         std::span<std::uint8_t> out) noexcept;  // Validate, Configure
std::size_t encode_camera_set_exposure(const CameraSetExposure& m, std::span<std::uint8_t> out) noexcept;
std::size_t encode_camera_release(std::uint32_t buffer_index, std::span<std::uint8_t> out) noexcept;
std::size_t encode_camera_info(const CameraInfo& m, std::span<std::uint8_t> out) noexcept;
std::size_t encode_camera_config_reply(
    CameraMsg type, const CameraConfigReply& m,
    std::span<std::uint8_t> out) noexcept;  // ValidateReply, ConfigureReply
std::size_t encode_camera_ack(const CameraAck& m, std::span<std::uint8_t> out) noexcept;
std::size_t encode_camera_exposure_reply(const CameraExposureReply& m, std::span<std::uint8_t> out) noexcept;
std::size_t encode_camera_error(const CameraError& m, std::span<std::uint8_t> out) noexcept;
std::size_t encode_camera_frame_ready(const CameraFrameReady& m, std::span<std::uint8_t> out) noexcept;

// ---- Decoders. Errors: kWrongLength (short or long record, text length
// disagreeing), kUnknownOpcode (type byte), kBadMagic (reserved bytes or
// flags not zero), kFieldOutOfRange (pixel format, error code, text length).

// The record's type. Errors: kWrongLength (< 4 bytes), kUnknownOpcode.
Result<CameraMsg> peek_camera_type(std::span<const std::uint8_t> bytes) noexcept;

// GetInfo, Start, Stop: only the header.
Result<CameraMsg> decode_camera_simple(std::span<const std::uint8_t> bytes) noexcept;
Result<CameraConfigBody> decode_camera_config_request(std::span<const std::uint8_t> bytes) noexcept;
Result<CameraSetExposure> decode_camera_set_exposure(std::span<const std::uint8_t> bytes) noexcept;
Result<std::uint32_t> decode_camera_release(std::span<const std::uint8_t> bytes) noexcept;
Result<CameraInfo> decode_camera_info(std::span<const std::uint8_t> bytes);
Result<CameraConfigReply> decode_camera_config_reply(std::span<const std::uint8_t> bytes);
Result<CameraAck> decode_camera_ack(std::span<const std::uint8_t> bytes) noexcept;
Result<CameraExposureReply> decode_camera_exposure_reply(std::span<const std::uint8_t> bytes) noexcept;
Result<CameraError> decode_camera_error(std::span<const std::uint8_t> bytes);
Result<CameraFrameReady> decode_camera_frame_ready(std::span<const std::uint8_t> bytes) noexcept;

}  // namespace emask::protocol::sim
