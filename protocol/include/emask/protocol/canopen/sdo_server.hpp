// SDO server transfer state machine over an abstract object dictionary: the
// simulator's virtual drive answers the master with it. Pure, no I/O, no
// allocation; values pass through a caller-provided fixed buffer, so the
// largest value the server can move is buffer.size() bytes.
//
// Behaviour:
//   - Expedited download: the dictionary's write() runs at once; its abort
//     code (or 0x60) is the reply. A download without size (0x22) hands all 4
//     bytes to write().
//   - Segmented download: segments are collected in the buffer and written in
//     one write() call when the last segment arrives; its result decides
//     between the last ack and an abort. A size larger than the buffer, more
//     bytes than indicated, or a total that differs from it abort 0x06070010.
//   - Upload: read() fills the buffer at the initiate request; values of 1..4
//     bytes go expedited, others (0 or > 4) segmented.
//   - A new initiate request replaces a transfer in progress (the client
//     retried); a segment outside a transfer, an unknown or malformed
//     command, or a wrong DLC is answered with abort 0x05040001; a wrong
//     toggle with 0x05030000. A client abort ends the transfer silently.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>

#include "emask/protocol/bytes.hpp"
#include "emask/protocol/canopen/frame.hpp"
#include "emask/protocol/canopen/sdo.hpp"
#include "emask/protocol/error.hpp"

namespace emask::protocol::canopen {

// What the server needs from a device's object dictionary.
class ObjectDictionary {
public:
    virtual ~ObjectDictionary() = default;

    // Copies the value of (index, sub) into `out` and sets `size` to its
    // length in bytes. Returns kNone, or the abort code to send, e.g.
    // kObjectDoesNotExist, kNoSubIndex, kWriteOnly, or kOutOfMemory if the
    // value is larger than out.size().
    virtual SdoAbortCode read(std::uint16_t index, std::uint8_t sub, MutableByteSpan out,
                              std::size_t& size) = 0;

    // Stores `value` in (index, sub). Returns kNone, or the abort code to
    // send, e.g. kReadOnly, kLengthMismatch, kValueTooHigh, kMappingTooLong.
    virtual SdoAbortCode write(std::uint16_t index, std::uint8_t sub, ByteSpan value) = 0;
};

class SdoServer {
public:
    // `node` is this server's node id (1..127: with another value it answers
    // nothing); `buffer` bounds the size of segmented values.
    SdoServer(std::uint8_t node, ObjectDictionary& dictionary, MutableByteSpan buffer) noexcept
        : node_(node), dictionary_(dictionary), buffer_(buffer) {}

    std::uint8_t node() const noexcept { return node_; }
    bool busy() const noexcept { return phase_ != Phase::kIdle; }

    // Feeds one received frame. Returns the reply to send, or nothing when the
    // frame is not an SDO request for this node (another id, or a flag set) or
    // is a client abort.
    std::optional<CanFrame> on_frame(const CanFrame& frame) noexcept;

    // The caller's server-side timer expired while busy(): returns abort
    // 0x05040000 and resets (nothing when idle).
    std::optional<CanFrame> on_timeout() noexcept;

    // Why the last request was refused as malformed, if it was.
    const std::optional<DecodeError>& last_error() const noexcept { return last_error_; }

private:
    enum class Phase : std::uint8_t { kIdle, kDownloading, kUploading };

    CanFrame reply(const SdoResponse& response) noexcept;
    CanFrame abort(std::uint16_t index, std::uint8_t sub, SdoAbortCode code) noexcept;
    CanFrame on_initiate_download(const SdoInitiate& request) noexcept;
    CanFrame on_download_segment(const SdoSegment& request) noexcept;
    CanFrame on_initiate_upload(const SdoInitiateUploadRequest& request) noexcept;
    CanFrame on_upload_segment(const SdoUploadSegmentRequest& request) noexcept;

    std::uint8_t node_;
    ObjectDictionary& dictionary_;
    MutableByteSpan buffer_;
    Phase phase_ = Phase::kIdle;
    std::uint16_t index_ = 0;
    std::uint8_t sub_ = 0;
    bool toggle_ = false;
    bool size_indicated_ = false;
    std::size_t size_ = 0;      // download: indicated size; upload: value size
    std::size_t position_ = 0;  // bytes moved so far
    std::optional<DecodeError> last_error_;
};

}  // namespace emask::protocol::canopen
