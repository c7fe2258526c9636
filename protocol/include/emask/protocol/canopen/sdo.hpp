// SDO frame codecs (CiA 301, expedited and segmented transfer; block transfer
// is not supported and decodes as an unknown command specifier).
//
// Every SDO frame has DLC 8. Byte 0 is the command specifier:
//
//   client -> server (COB-ID 0x600 + node), "requests"
//     001x nnes  index  sub  d[4]   initiate download (0x23/27/2B/2F expedited
//                                   with size, 0x22 expedited without size,
//                                   0x21 segmented with size in d, 0x20 without)
//     000t nnnc  seg[7]             download segment
//     0100 0000  index  sub  -      initiate upload (0x40)
//     011t 0000  -                  upload segment request (0x60 / 0x70)
//     1000 0000  index  sub  code   abort (0x80)
//
//   server -> client (COB-ID 0x580 + node), "responses"
//     0110 0000  index  sub  -      initiate download response (0x60)
//     001t 0000  -                  download segment response (0x20 / 0x30)
//     010x nnes  index  sub  d[4]   initiate upload response (0x43/47/4B/4F
//                                   expedited, 0x42 without size, 0x41/0x40
//                                   segmented)
//     000t nnnc  seg[7]             upload segment response
//     1000 0000  index  sub  code   abort (0x80)
//
//   n = number of bytes in d / seg that carry no data; e = expedited;
//   s = size indicated; t = toggle (starts at 0, alternates); c = last segment.
//
// Decoders reject reserved bits of byte 0 that are set, but ignore the content
// of bytes that carry no data (the n unused bytes and the reserved bytes
// marked "-"): devices differ there, and the decoded value zeroes them, so
// encode(decode(f)) equals f in every byte that carries meaning.
#pragma once

#include <array>
#include <cstdint>
#include <variant>

#include "emask/protocol/canopen/frame.hpp"
#include "emask/protocol/canopen/sdo_abort.hpp"
#include "emask/protocol/error.hpp"

namespace emask::protocol::canopen {

inline constexpr std::size_t kSdoFrameLength = 8;
inline constexpr std::size_t kSdoExpeditedMax = 4;  // data bytes in an expedited transfer
inline constexpr std::size_t kSdoSegmentMax = 7;    // data bytes in one segment

// Initiate download request (client) and initiate upload response (server):
// the same layout in both directions.
struct SdoInitiate {
    std::uint16_t index = 0;
    std::uint8_t sub = 0;
    bool expedited = false;       // e: the data is in this frame
    bool size_indicated = false;  // s
    // expedited, size indicated:   1..4, the number of valid bytes in data
    // expedited, size unspecified: 4 (all of data is carried; 0x22 / 0x42)
    // segmented, size indicated:   the total number of bytes to follow
    // segmented, size unspecified: 0
    std::uint32_t size = 0;
    std::array<std::uint8_t, kSdoExpeditedMax> data{};  // expedited only; bytes past size are 0

    friend bool operator==(const SdoInitiate&, const SdoInitiate&) = default;
};

// Download segment request (client) and upload segment response (server).
struct SdoSegment {
    bool toggle = false;
    bool last = false;                                // c: no more segments follow
    std::uint8_t length = 0;                          // 0..7 valid bytes in data (7 - n)
    std::array<std::uint8_t, kSdoSegmentMax> data{};  // bytes past length are 0

    friend bool operator==(const SdoSegment&, const SdoSegment&) = default;
};

struct SdoInitiateUploadRequest {
    std::uint16_t index = 0;
    std::uint8_t sub = 0;
    friend bool operator==(const SdoInitiateUploadRequest&, const SdoInitiateUploadRequest&) = default;
};

struct SdoUploadSegmentRequest {
    bool toggle = false;
    friend bool operator==(const SdoUploadSegmentRequest&, const SdoUploadSegmentRequest&) = default;
};

struct SdoInitiateDownloadResponse {
    std::uint16_t index = 0;
    std::uint8_t sub = 0;
    friend bool operator==(const SdoInitiateDownloadResponse&, const SdoInitiateDownloadResponse&) = default;
};

struct SdoDownloadSegmentResponse {
    bool toggle = false;
    friend bool operator==(const SdoDownloadSegmentResponse&, const SdoDownloadSegmentResponse&) = default;
};

// Abort transfer, either direction.
struct SdoAbort {
    std::uint16_t index = 0;
    std::uint8_t sub = 0;
    SdoAbortCode code = SdoAbortCode::kGeneral;  // never kNone
    friend bool operator==(const SdoAbort&, const SdoAbort&) = default;
};

// What a client sends. SdoInitiate = initiate download, SdoSegment = download
// segment.
using SdoRequest =
    std::variant<SdoInitiate, SdoSegment, SdoInitiateUploadRequest, SdoUploadSegmentRequest, SdoAbort>;

// What a server sends. SdoInitiate = initiate upload response, SdoSegment =
// upload segment response.
using SdoResponse =
    std::variant<SdoInitiateDownloadResponse, SdoDownloadSegmentResponse, SdoInitiate, SdoSegment, SdoAbort>;

// Builds the 8-byte frame 0x600 + node.
// Errors: kFieldOutOfRange "Sdo.node" (not 1..127), and the field checks of
// the message: kFieldOutOfRange "SdoInitiate.size" (expedited size not 1..4,
// or not 4 when unspecified), kInconsistent "SdoInitiate.size" (size given for
// a segmented transfer without size indication), kFieldOutOfRange
// "SdoSegment.length" (> 7), kFieldOutOfRange "SdoAbort.code" (kNone).
Result<CanFrame> encode_sdo_request(std::uint8_t node, const SdoRequest& request) noexcept;

// Builds the 8-byte frame 0x580 + node. Errors as encode_sdo_request().
Result<CanFrame> encode_sdo_response(std::uint8_t node, const SdoResponse& response) noexcept;

// Decodes a frame sent to server `node` (COB-ID 0x600 + node).
// Errors: check_frame() errors; kFieldOutOfRange "Sdo.node" (node not
// 1..127); kFieldOutOfRange "Sdo.cob_id" (id != 0x600 + node); kWrongLength
// "Sdo.len" (len != 8); kUnknownOpcode "Sdo.command" (command specifier 5..7:
// block transfer or undefined); kBadMagic "Sdo.command.reserved" (a reserved
// bit of byte 0 set); kInconsistent "SdoInitiate.n" (n != 0 where s or e is
// clear); kFieldOutOfRange "SdoAbort.code" (code 0).
Result<SdoRequest> decode_sdo_request(const CanFrame& frame, std::uint8_t node) noexcept;

// Decodes a frame sent by server `node` (COB-ID 0x580 + node). Errors as
// decode_sdo_request().
Result<SdoResponse> decode_sdo_response(const CanFrame& frame, std::uint8_t node) noexcept;

}  // namespace emask::protocol::canopen
