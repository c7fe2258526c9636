// The host end of the appliance's USB-HID link for whole-daemon tests: one
// thread (the test's) sends Commands and reads every input report, sorting
// them into replies, Status reports, assembled CentroidFrames and blob
// chunks. The link is `hidsock:PATH` (emask-sim's virtual HID link); the
// host endpoint learns N from it and reconnects by itself after an unplug.
//
// Every call that waits keeps reading, so the device never finds the host's
// 64-report queue full while a test waits for something.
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

namespace emask::firmware::daemon::testing {

// One whole CentroidFrame (all its parts), as the host saw it.
struct AssembledFrame {
    protocol::hid::FrameHeader header;
    std::vector<protocol::hid::SpotRecord> spots;
    drivers::MonotonicUs received_us = 0;  // host clock when its last part arrived
};

struct ReceivedStatus {
    protocol::hid::Status status;
    drivers::MonotonicUs received_us = 0;
};

// What the client saw, for assertions and messages.
struct DeviceClientCounters {
    std::uint64_t reports = 0;
    std::uint64_t undecodable = 0;  // an input report that did not decode
    std::uint64_t statuses = 0;
    std::uint64_t replies = 0;
    std::uint64_t stray_replies = 0;  // a Reply nobody was waiting for (kept in stray_replies())
    std::uint64_t frame_parts = 0;
    std::uint64_t frames = 0;
    std::uint64_t blob_chunks = 0;
    std::uint64_t blob_chunks_ignored = 0;  // no transfer of that blob_id running
    std::uint64_t blob_resumes = 0;         // fetch-blob sent again at the resume offset
    std::uint64_t link_errors = 0;          // receive/send failures other than a timeout (unplug, ...)
    std::uint64_t commands_sent = 0;
};

// One fetch-blob in progress. At namespace scope rather than nested in
// DeviceClient: clang evaluates std::optional's is_constructible for a nested
// class with default member initialisers while the enclosing class is still
// incomplete, and then refuses emplace().
struct BlobTransfer {
    protocol::hid::BlobReceiver receiver;
    std::vector<std::uint8_t> data;
    bool complete = false;
    bool gap = false;
    bool failed = false;
    std::string failure;
    drivers::MonotonicUs last_chunk_us = 0;
};

class DeviceClient {
public:
    // Opens `hidsock:PATH`, retrying until the daemon's device end is on the
    // link or `timeout` passes. Errors: the last open error (kNotFound while
    // no device end is connected, kProtocol for another report size).
    static drivers::Expected<DeviceClient> connect(const std::string& hidsock_path,
                                                   std::chrono::milliseconds timeout);

    DeviceClient(DeviceClient&&) noexcept;
    DeviceClient& operator=(DeviceClient&&) noexcept;
    ~DeviceClient();

    // Sends `args` with a new request id and waits for its Reply (part 0),
    // sorting every other report meanwhile. Errors: kTimeout ("no reply to
    // OPCODE (request R) within T ms"), kInvalidArgument (args the encoder
    // refuses), kDisconnected (the link stayed down until the deadline).
    drivers::Expected<protocol::hid::Reply> command(const protocol::hid::CommandArgs& args,
                                                    std::chrono::milliseconds timeout);
    // As command(), but waits for every part (list-sessions), in part order.
    drivers::Expected<std::vector<protocol::hid::Reply>> command_parts(const protocol::hid::CommandArgs& args,
                                                                       std::chrono::milliseconds timeout);
    // Sends a raw report (N bytes, byte 0 = 0x10; for malformed-command
    // tests) and waits for the Reply whose request_id is `request_id`.
    drivers::Expected<protocol::hid::Reply> send_raw(std::span<const std::uint8_t> report,
                                                     std::uint16_t request_id,
                                                     std::chrono::milliseconds timeout);

    // Waits for a Status report received from now on that satisfies `pred`.
    // Errors: kTimeout naming the last state and fault bits seen.
    drivers::Expected<protocol::hid::Status> wait_status(
        const std::function<bool(const protocol::hid::Status&)>& pred, std::chrono::milliseconds timeout);
    const std::optional<protocol::hid::Status>& last_status() const noexcept { return last_status_; }
    // Every Status report so far, with the host time it arrived.
    const std::vector<ReceivedStatus>& status_history() const noexcept { return statuses_; }
    void clear_status_history() { statuses_.clear(); }

    // Frames assembled since the last call (oldest first).
    std::vector<AssembledFrame> take_frames();
    const protocol::hid::FrameAssembler& assembler() const noexcept { return *assembler_; }

    // Every session, newest first (asks again from start_index + count while
    // the device has more). Errors: as command(); kProtocol for a result other
    // than ok or a payload that does not decode.
    drivers::Expected<std::vector<protocol::hid::SessionEntry>> list_sessions(
        std::chrono::milliseconds timeout = std::chrono::milliseconds(5000));

    // Fetches one file of a session. Resumes with fetch-blob(offset) on a gap
    // or when the chunks stall for 1 s, starts again from 0 if the blob
    // changed, and checks the whole blob's CRC-32 (BlobReceiver). Errors:
    // kNotFound (the device answered not-found), kProtocol (another result,
    // a CRC mismatch, an overrun), kTimeout (not complete in time).
    drivers::Expected<std::vector<std::uint8_t>> fetch_blob(std::uint32_t session, const std::string& name,
                                                            std::chrono::milliseconds timeout);

    // Reads and sorts reports for this long (also while the link is down).
    void pump(std::chrono::milliseconds for_how_long);

    // Replies that arrived while nobody waited for their request id.
    const std::vector<protocol::hid::Reply>& stray_replies() const noexcept { return stray_replies_; }
    const DeviceClientCounters& counters() const noexcept { return counters_; }
    drivers::HidEndpoint& endpoint() { return *endpoint_; }
    std::uint16_t next_request_id() noexcept { return ++request_id_ == 0 ? ++request_id_ : request_id_; }

private:
    explicit DeviceClient(std::unique_ptr<drivers::HidEndpoint> endpoint);
    // Sends one encoded command report, retrying while the OUT slot is busy
    // or the link is down, until `deadline_us`.
    drivers::Status send_report(std::span<const std::uint8_t> report, drivers::MonotonicUs deadline_us);
    // Receives at most one report (waiting up to `wait_ms`) and sorts it.
    // Returns the Reply if it is one for `want_request_id` (when set).
    std::optional<protocol::hid::Reply> read_one(std::int32_t wait_ms, std::optional<std::uint16_t> want);
    drivers::Expected<protocol::hid::Reply> wait_reply(std::uint16_t request_id, protocol::hid::Opcode opcode,
                                                       drivers::MonotonicUs deadline_us);
    drivers::Expected<protocol::hid::Reply> fetch_request(std::uint32_t session, const std::string& name,
                                                          std::uint32_t offset,
                                                          drivers::MonotonicUs deadline_us);

    std::unique_ptr<drivers::HidEndpoint> endpoint_;
    std::vector<std::uint8_t> rx_;
    std::unique_ptr<std::vector<protocol::hid::SpotRecord>> spot_storage_;
    std::unique_ptr<protocol::hid::FrameAssembler> assembler_;
    std::vector<AssembledFrame> frames_;
    std::optional<protocol::hid::Status> last_status_;
    std::vector<ReceivedStatus> statuses_;
    std::vector<protocol::hid::Reply> stray_replies_;
    std::optional<BlobTransfer> blob_;
    // The blob_id whose chunks are wanted; none while a (re)quest's reply is
    // awaited, so that chunks of the abandoned transfer are ignored.
    std::optional<std::uint16_t> blob_id_;
    std::uint16_t request_id_ = 0;
    DeviceClientCounters counters_;
};

}  // namespace emask::firmware::daemon::testing
