// SDO client transfer state machine: pure, no I/O, no allocation, no clock.
//
// The caller owns the bus and the timer:
//   1. start_upload() / start_download() returns the first request frame; send it
//      and arm a timer (the timeout is the caller's choice, typically 100..1000 ms).
//   2. Feed every received frame to on_frame(). Frames with another id are
//      kIgnored. Otherwise the step says: kSend the next request (re-arm the
//      timer), kDone, or kAborted (send step.frame if present).
//   3. When the timer fires, call on_timeout(): it aborts with 0x05040000 and
//      returns the abort frame to send.
//
// Checks on every reply: command specifier expected in this phase (else abort
// 0x05040001), index/sub echo the request (else abort 0x06040043, as
// CANopenNode's client does), toggle alternates (else 0x05030000), the data
// fits the caller's buffer and matches the indicated size (else 0x06070010).
// A server abort ends the transfer with the server's code and no frame.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>

#include "emask/protocol/bytes.hpp"
#include "emask/protocol/canopen/frame.hpp"
#include "emask/protocol/canopen/sdo.hpp"
#include "emask/protocol/error.hpp"

namespace emask::protocol::canopen {

enum class SdoStatus : std::uint8_t {
    kIgnored,  // not an SDO response for this transfer; nothing changed
    kSend,     // send step.frame, re-arm the timeout
    kDone,     // transfer complete; for uploads step.size bytes are in the buffer
    kAborted,  // transfer ended with step.abort_code; send step.frame if present
};

struct SdoStep {
    SdoStatus status = SdoStatus::kIgnored;
    // kSend: the next request. kAborted: the abort frame to send when the
    // client aborted; empty when the server aborted.
    std::optional<CanFrame> frame;
    SdoAbortCode abort_code = SdoAbortCode::kNone;
    // kDone after an upload: bytes written to the buffer.
    std::size_t size = 0;
    // kDone after an upload: false only when the server sent an expedited
    // reply without size (0x42): then size is min(4, buffer) and the value's
    // true length is its type's length, which the caller knows.
    bool size_exact = true;
    // kAborted because a reply was malformed: what was wrong with it.
    std::optional<DecodeError> error;
};

class SdoClient {
public:
    // `node` is the server's node id (1..127); checked by start_*().
    explicit SdoClient(std::uint8_t node) noexcept : node_(node) {}

    std::uint8_t node() const noexcept { return node_; }
    bool busy() const noexcept { return phase_ != Phase::kIdle; }

    // Reads (index, sub) into `buffer` (the maximum value size). The buffer
    // must stay valid until the transfer ends.
    // Errors: kFieldOutOfRange "SdoClient.node"; kInconsistent
    // "SdoClient.busy" (a transfer is running); kWrongLength
    // "SdoClient.buffer" (empty buffer).
    Result<CanFrame> start_upload(std::uint16_t index, std::uint8_t sub, MutableByteSpan buffer) noexcept;

    // Writes `value` (1 byte .. 4 GiB; <= 4 bytes go expedited) to (index,
    // sub). The value must stay valid until the transfer ends.
    // Errors: as start_upload(), and kWrongLength "SdoClient.value" (empty).
    Result<CanFrame> start_download(std::uint16_t index, std::uint8_t sub, ByteSpan value) noexcept;

    // Feeds one received frame. Only frames with can_id == 0x580 + node (no
    // flags) are considered; everything else is kIgnored, as is any frame when
    // no transfer is running.
    SdoStep on_frame(const CanFrame& frame) noexcept;

    // The caller's timer expired: abort 0x05040000 (kIgnored when idle).
    SdoStep on_timeout() noexcept;

    // The caller gives up: returns the abort frame with `code` (kIgnored when idle).
    SdoStep abort(SdoAbortCode code) noexcept;

private:
    enum class Phase : std::uint8_t {
        kIdle,
        kDownloadInitiate,  // sent initiate download, awaiting 0x60
        kDownloadSegment,   // sent a download segment, awaiting 0x20/0x30
        kUploadInitiate,    // sent 0x40, awaiting the initiate upload response
        kUploadSegment,     // sent 0x60/0x70, awaiting a segment
    };

    Result<CanFrame> check_start(MutableByteSpan buffer, std::size_t value_size) const noexcept;
    SdoStep client_abort(SdoAbortCode code, std::optional<DecodeError> error = std::nullopt) noexcept;
    SdoStep send(const SdoRequest& request) noexcept;
    SdoStep next_download_segment() noexcept;
    SdoStep on_download_initiate(const SdoResponse& response) noexcept;
    SdoStep on_download_segment(const SdoResponse& response) noexcept;
    SdoStep on_upload_initiate(const SdoResponse& response) noexcept;
    SdoStep on_upload_segment(const SdoResponse& response) noexcept;
    SdoStep done(std::size_t size, bool size_exact) noexcept;

    std::uint8_t node_;
    Phase phase_ = Phase::kIdle;
    std::uint16_t index_ = 0;
    std::uint8_t sub_ = 0;
    bool toggle_ = false;
    bool last_sent_ = false;           // download: the segment in flight has c = 1
    bool size_indicated_ = false;      // upload: the server gave a total size
    std::uint32_t expected_size_ = 0;  // upload: the indicated total size
    std::size_t transferred_ = 0;      // bytes sent (download) / received (upload)
    std::size_t in_flight_ = 0;        // download: bytes in the segment awaiting ack
    ByteSpan value_;                   // download source
    MutableByteSpan buffer_;           // upload destination
};

}  // namespace emask::protocol::canopen
