// The host end of the appliance's USB-HID link (docs/protocol.md §1): one
// thread owns a DeviceClient, sends Commands and reads every input report,
// sorting them into replies, Status reports, reassembled CentroidFrames and
// blob chunks. Backends: `hidapi:VID:PID[:SERIAL]` (a real appliance) or
// `hidsock:PATH` (emask-sim's virtual link). After an unplug the endpoint
// reopens by itself; the client just keeps reading.
//
// Every call that waits keeps reading, so the device never finds the host's
// report queue full while the caller waits for something.
//
// OpenCV-free (host library emask_host_device); used by the `emask` CLI, the
// live pipeline, the viewer and the whole-daemon tests.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "emask/drivers/clock.hpp"
#include "emask/drivers/hid_endpoint.hpp"
#include "emask/drivers/status.hpp"
#include "emask/protocol/hid/blob_receiver.hpp"
#include "emask/protocol/hid/centroid_frame.hpp"
#include "emask/protocol/hid/command.hpp"
#include "emask/protocol/hid/frame_assembler.hpp"
#include "emask/protocol/hid/reply.hpp"
#include "emask/protocol/hid/reply_payloads.hpp"
#include "emask/protocol/hid/status.hpp"

namespace emask::host::device {

using drivers::Expected;
using drivers::MonotonicUs;
using drivers::Status;
using drivers::StatusCode;

// One whole CentroidFrame (all its parts) as a view, valid only inside the
// FrameHandler call (no allocation on the live path).
struct FrameView {
    const protocol::hid::FrameHeader& header;
    std::span<const protocol::hid::SpotRecord> spots;
    MonotonicUs received_us;  // host CLOCK_MONOTONIC when its last part arrived
    // frame_seq distance to the previous complete frame − 1 (0 when none were
    // skipped, and for the first frame); wraps of the u32 counter handled.
    std::uint32_t frames_skipped_before;
};
using FrameHandler = std::function<void(const FrameView&)>;

// One whole CentroidFrame, copied (take_frames()).
struct AssembledFrame {
    protocol::hid::FrameHeader header;
    std::vector<protocol::hid::SpotRecord> spots;
    MonotonicUs received_us = 0;
};

struct ReceivedStatus {
    protocol::hid::Status status;
    MonotonicUs received_us = 0;
};
using StatusHandler = std::function<void(const ReceivedStatus&)>;

// What the client saw.
struct DeviceClientCounters {
    std::uint64_t reports = 0;
    std::uint64_t undecodable = 0;  // an input report that did not decode
    std::uint64_t statuses = 0;
    std::uint64_t replies = 0;
    std::uint64_t stray_replies = 0;  // a Reply nobody was waiting for
    std::uint64_t frame_parts = 0;
    std::uint64_t frames = 0;             // complete frames presented
    std::uint64_t frames_incomplete = 0;  // a part went missing (never presented)
    std::uint64_t parts_orphaned = 0;     // parts of a frame whose start was missed
    std::uint64_t frame_seq_gaps = 0;     // gaps in frame_seq between complete frames
    std::uint64_t frames_skipped = 0;     // frames missing in those gaps, in total
    std::uint64_t blob_chunks = 0;
    std::uint64_t blob_chunks_ignored = 0;  // no transfer of that blob_id running
    std::uint64_t blob_resumes = 0;         // fetch-blob sent again at the resume offset
    std::uint64_t command_retries = 0;      // commands sent again after no reply
    std::uint64_t link_errors = 0;          // receive/send failures other than a timeout
    std::uint64_t commands_sent = 0;
};

// How long to wait for a Reply, and how often to ask again when none comes.
// Only idempotent opcodes are retried (get-info, get-status, list-sessions,
// fetch-blob, stop, clear-fault, delete-session, set-light, set-spots); a
// retry reuses the request id, so a late Reply to the first try still counts.
struct CommandPolicy {
    std::chrono::milliseconds timeout{2000};  // per try
    int retries = 2;                          // extra tries after the first
};

// Progress of a blob transfer: bytes held so far and the whole length.
using BlobProgress = std::function<void(std::uint64_t done_bytes, std::uint64_t total_bytes)>;
// The blob's bytes as they arrive, in order: `bytes` sit at `offset` of the
// whole blob and continue what came before, except after a restart from 0
// (the blob changed during the transfer), where `offset` is lower than the
// end so far: drop what lies at or after it. Lets a caller keep what arrived
// (NAME.partial) even when the transfer then fails or the process dies.
using BlobSink = std::function<void(std::uint64_t offset, std::span<const std::uint8_t> bytes)>;

class DeviceClient {
public:
    // Opens `url` (hidapi:... or hidsock:...), retrying while the device is
    // not there (kNotFound) until `timeout`. Errors: the last open error, e.g.
    // kNotFound "no HID device 1209:e4a5 found (is the appliance plugged in?
    // udev rule installed?)", kPermission naming the udev rule, kProtocol for
    // another report size, kInvalidArgument for a malformed URL.
    static Expected<DeviceClient> connect(const std::string& url, std::chrono::milliseconds timeout);
    // Wraps an endpoint that is already open (a host-side one: a test's
    // scripted endpoint, or one the caller opened itself); url() is its URL.
    static DeviceClient adopt(std::unique_ptr<drivers::HidEndpoint> endpoint);

    DeviceClient(DeviceClient&&) noexcept;
    DeviceClient& operator=(DeviceClient&&) noexcept;
    ~DeviceClient();

    const std::string& url() const noexcept;

    // Sends `args` with a new request id and waits for its Reply (part 0),
    // retrying per `policy`. Returns the Reply whatever its result code (see
    // check_reply). Errors: kTimeout ("no reply to OPCODE (request R) after N
    // tries of T ms"), kInvalidArgument (args the encoder refuses),
    // kDisconnected (the link stayed down until the deadline).
    Expected<protocol::hid::Reply> command(const protocol::hid::CommandArgs& args,
                                           const CommandPolicy& policy = {});
    // As command(), but waits for every part (list-sessions), in part order.
    Expected<std::vector<protocol::hid::Reply>> command_parts(const protocol::hid::CommandArgs& args,
                                                              const CommandPolicy& policy = {});
    // command() and then check_reply(): ok and limited succeed, every other
    // result is an error (see check_reply).
    Expected<protocol::hid::Reply> command_ok(const protocol::hid::CommandArgs& args,
                                              const CommandPolicy& policy = {});
    // Sends a raw report (N bytes, byte 0 = 0x10; malformed-command tests)
    // and waits for the Reply whose request_id is `request_id`.
    Expected<protocol::hid::Reply> send_raw(std::span<const std::uint8_t> report, std::uint16_t request_id,
                                            std::chrono::milliseconds timeout);

    // get-info, decoded. Errors: as command_ok; kProtocol for a bad payload.
    Expected<protocol::hid::InfoReply> info(const CommandPolicy& policy = {});
    // get-status and the Status that follows it.
    Expected<protocol::hid::Status> status(const CommandPolicy& policy = {});

    // Waits for a Status report received from now on that satisfies `pred`.
    // Errors: kTimeout naming the last state and fault bits seen.
    Expected<protocol::hid::Status> wait_status(const std::function<bool(const protocol::hid::Status&)>& pred,
                                                std::chrono::milliseconds timeout);
    const std::optional<protocol::hid::Status>& last_status() const noexcept;
    // Every Status report so far (kept only while keep_history is on: the
    // default; a long-running viewer turns it off).
    const std::vector<ReceivedStatus>& status_history() const noexcept;
    void clear_status_history();
    void keep_status_history(bool keep);

    // Called on the client's thread for each Status / complete frame as it is
    // sorted. With a frame handler set, frames are not also queued for
    // take_frames(). An incomplete frame is never presented.
    void on_status(StatusHandler handler);
    void on_frame(FrameHandler handler);
    // Frames assembled since the last call (oldest first), without a handler.
    std::vector<AssembledFrame> take_frames();

    // Every session, newest first (asks again from start_index + count while
    // the device has more). Errors: as command_ok; kProtocol for a payload
    // that does not decode.
    Expected<std::vector<protocol::hid::SessionEntry>> list_sessions(const CommandPolicy& policy = {});

    // Fetches one file of a session from byte `offset` (0, or the length the
    // caller already holds: `prefix` must be those bytes, so that the whole
    // blob's CRC-32 can be checked). Asks again at the resume offset on a gap
    // or when chunks stall for 1 s, starts from 0 if the blob changed, and
    // checks the whole blob's CRC-32. Returns the bytes from `offset` on;
    // `sink` (optional) sees them as they arrive, before the final check.
    // Errors: kNotFound (the device answered not-found), kProtocol (another
    // result, a CRC mismatch, an overrun), kTimeout (not complete in time).
    Expected<std::vector<std::uint8_t>> fetch_blob(std::uint32_t session, const std::string& name,
                                                   std::chrono::milliseconds timeout,
                                                   std::span<const std::uint8_t> prefix = {},
                                                   const BlobProgress& progress = {},
                                                   const BlobSink& sink = {});

    // Reads and sorts reports for this long (also while the link is down).
    void pump(std::chrono::milliseconds for_how_long);
    // Reads and sorts at most one report, waiting up to wait_ms; true if one
    // arrived (the live loop's step).
    bool pump_one(std::int32_t wait_ms);

    const std::vector<protocol::hid::Reply>& stray_replies() const noexcept;
    const DeviceClientCounters& counters() const noexcept;
    const protocol::hid::FrameAssembler& assembler() const noexcept;
    drivers::HidEndpoint& endpoint();
    std::uint16_t next_request_id() noexcept;

private:
    struct Impl;
    explicit DeviceClient(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

// A Reply's result as a Status: ok and limited → ok; bad-state →
// kUnsupported "OPCODE refused: not allowed in state S" (S from the last
// Status, when known), bad-argument → kInvalidArgument, unknown-opcode →
// kUnsupported "the firmware does not know OPCODE (older firmware?)",
// malformed → kProtocol, busy → kBusy, not-found → kNotFound, storage-error
// → kIo, fault-active → kUnsupported naming the fault bits, internal-error
// → kProtocol "the firmware failed (see its log)". Every message names the
// opcode and the result code's name.
Status check_reply(const protocol::hid::Reply& reply,
                   const std::optional<protocol::hid::Status>& last_status);

// "estop|drive_heartbeat" for fault bits (docs/protocol.md §1.5); "none" for 0.
std::string fault_names(std::uint32_t fault_bits);

}  // namespace emask::host::device
