// HidService: the one thread of emaskd that owns the device-side HID
// endpoint and does every HID read and write (docs/firmware-hid-service.md).
//
// The endpoint is not thread-safe and a write may wait for the host to poll
// (f_hid has one IN request), so nobody else touches it: the control loop
// pops decoded commands and posts replies and Status, the frame path posts
// pre-encoded CentroidFrame reports, the storage thread posts replies and
// blob chunks. Every hand-over is a fixed-capacity queue; a full queue is
// refused and counted, never waited for on the real-time path.
//
// Send order each round: replies, then a due or forced Status, then frame
// reports (oldest first), then blob chunks. Status goes out every
// status_period while the link is up whatever else is queued.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <thread>
#include <vector>

#include "daemon/common/bounded_queue.hpp"
#include "daemon/common/sinks.hpp"
#include "daemon/hid/frame_report_ring.hpp"
#include "emask/drivers/clock.hpp"
#include "emask/drivers/hid_endpoint.hpp"
#include "emask/drivers/unique_fd.hpp"
#include "emask/protocol/hid/blob_chunk.hpp"
#include "emask/protocol/hid/centroid_frame.hpp"
#include "emask/protocol/hid/command.hpp"
#include "emask/protocol/hid/reply.hpp"
#include "emask/protocol/hid/status.hpp"

namespace emask::firmware::daemon {

struct HidServiceOptions {
    std::chrono::milliseconds status_period{50};  // periodic Status (20 Hz) while the link is up
    std::size_t command_queue = 32;
    std::size_t reply_queue = 32;
    std::size_t frame_queue_reports = 512;  // pre-encoded CentroidFrame reports
    std::size_t blob_queue_reports = 32;
    std::int32_t send_timeout_ms = 20;  // per report; longer = the host is not reading: counted, dropped
    // common/sinks.hpp; called on the HID thread after a frame's last part is written.
    FrameWrittenHook frame_written;
};

struct HidServiceStats {
    std::uint64_t commands_received = 0,
                  commands_malformed = 0 /* answered kMalformed/kUnknownOpcode by the service */,
                  commands_refused = 0 /* command queue full: answered kBusy by the service */;
    std::uint64_t replies_sent = 0, replies_not_delivered = 0, replies_refused = 0 /* queue full */;
    std::uint64_t status_sent = 0, status_not_delivered = 0;
    std::uint64_t frames_posted = 0, frames_refused = 0 /* queue full */, frame_reports_sent = 0,
                  frame_reports_not_delivered = 0;
    std::uint64_t blob_chunks_sent = 0, blob_chunks_not_delivered = 0;
    std::uint64_t link_changes = 0;
    drivers::HidLinkState link = drivers::HidLinkState::kDown;
    drivers::HidEndpointStats endpoint;
    // Added beyond the brief:
    std::uint64_t frames_oversized = 0;  // of frames_refused: more spots than one frame can carry at this N
    std::uint64_t frames_invalid = 0;    // of frames_refused: a spot did not encode (state, x/y range)
    std::uint64_t blob_chunks_refused =
        0;                             // send_blob_chunk found no room in time, or the chunk was too long
    std::uint64_t frames_written = 0;  // frames whose every part was written (frame_written calls)
    // Replies that could not be encoded (a bug in the caller; logged): payload
    // too long for N is refused at post (in replies_refused), anything else is
    // dropped at send (in replies_not_delivered).
    std::uint64_t replies_invalid = 0;
    // Every report the host did not get: the *_not_delivered counters (offered
    // to the link and not taken, or dropped while the link was down) plus
    // replies_refused. Sent as Status.undelivered_report_count.
    std::uint64_t undelivered() const noexcept;
};

class HidService final : public FrameSink, public HostReplySink {
public:
    // Starts the HID thread. Returns nullptr (and logs why) when `endpoint`
    // is null or not a device-side endpoint.
    static std::unique_ptr<HidService> start(std::unique_ptr<drivers::HidEndpoint> endpoint,
                                             HidServiceOptions options = {});
    ~HidService();  // stops and joins (sends nothing more)

    HidService(const HidService&) = delete;
    HidService& operator=(const HidService&) = delete;

    protocol::hid::ReportSize report_size() const noexcept override;

    // Commands, for the control thread. command_fd() is readable while decoded commands are queued.
    int command_fd() const noexcept;
    bool pop_command(protocol::hid::Command& out);

    // Outgoing, from any thread, never waiting:
    bool post_reply(const protocol::hid::Reply& reply);  // false: queue full (counted)
    // Latest value wins; send_now: right after the pending reply (get-status:
    // post_reply() first, then publish_status(..., true)). The service sets
    // timestamp_us (when it builds the report) and undelivered_report_count
    // (stats().undelivered()); every other field is sent as given.
    void publish_status(const protocol::hid::Status& status, bool send_now = false);
    // FrameSink: all parts or none. No allocation, no I/O but one eventfd write.
    bool post_frame(const protocol::hid::FrameHeader& header,
                    std::span<const protocol::hid::SpotRecord> spots, drivers::MonotonicUs dequeued_us,
                    drivers::MonotonicUs tracked_us) override;

    // For the storage thread (may wait up to timeout for room):
    bool send_reply_wait(const protocol::hid::Reply& reply, std::chrono::milliseconds timeout) override;
    bool send_blob_chunk(const protocol::hid::BlobChunk& chunk, std::chrono::milliseconds timeout) override;

    HidServiceStats stats() const;
    drivers::HidLinkState link_state() const noexcept;

private:
    HidService(std::unique_ptr<drivers::HidEndpoint> endpoint, HidServiceOptions options);

    // --- the HID thread (hid_service_loop.cpp) ---
    using Clock = std::chrono::steady_clock;
    void run() noexcept;
    void run_round();
    void wait_for_work(Clock::time_point now);
    void receive_commands();
    void take_command_report(std::span<const std::uint8_t> report);
    void queue_own_reply(const protocol::hid::Reply& reply);
    void send_replies();
    void send_status_if_due();
    void send_frames();
    void send_blobs();
    void drop_while_link_down();
    bool link_up() const noexcept;
    bool reply_waiting_to_send() const;
    bool status_due(Clock::time_point now) const noexcept;
    bool should_yield_to_higher_priority() const;
    drivers::Status send_report(std::span<const std::uint8_t> report);
    void note_link_state();
    void publish_endpoint_stats();

    std::unique_ptr<drivers::HidEndpoint> endpoint_;
    const HidServiceOptions options_;
    const protocol::hid::ReportSize size_;
    const std::size_t n_;  // report bytes

    BoundedQueue<protocol::hid::Command> commands_;
    BoundedQueue<protocol::hid::Reply> replies_;
    BoundedQueue<protocol::hid::BlobChunk> blobs_;
    FrameReportRing frames_;

    // Latest Status from the control thread.
    mutable std::mutex status_mutex_;
    protocol::hid::Status latest_status_{};
    std::atomic<bool> status_forced_{false};

    // Counters: the HID thread's under stats_mutex_, the producers' atomic.
    mutable std::mutex stats_mutex_;
    HidServiceStats stats_{};
    std::atomic<std::uint64_t> replies_refused_{0};
    std::atomic<std::uint64_t> replies_invalid_at_post_{0};
    std::atomic<std::uint64_t> frames_posted_{0};
    std::atomic<std::uint64_t> frames_refused_{0};
    std::atomic<std::uint64_t> frames_oversized_{0};
    std::atomic<std::uint64_t> frames_invalid_{0};
    std::atomic<std::uint64_t> blob_chunks_refused_{0};
    std::atomic<drivers::HidLinkState> link_{drivers::HidLinkState::kDown};

    drivers::UniqueFd wake_;  // eventfd: stop, forced Status
    std::atomic<bool> stop_{false};

    // HID-thread state.
    std::vector<std::uint8_t> rx_;  // N + 1 bytes, so over-long reports are seen
    std::vector<std::uint8_t> tx_;  // N bytes
    bool reply_in_flight_ = false;  // reply_ failed at least once and waits for its next try
    protocol::hid::Reply reply_{};
    int reply_tries_ = 0;
    Clock::time_point reply_retry_at_{};
    Clock::time_point next_status_at_{};
    bool status_invalid_logged_ = false;
    bool frame_failed_ = false;  // a part of the frame in progress was not delivered: drop its rest

    std::thread thread_;  // last: starts after every member above exists
};

}  // namespace emask::firmware::daemon
