// The seams between emaskd's real-time frame path and the threads that do
// I/O for it (docs/firmware.md "Threads"). The pipelines (pipeline/) only
// see these interfaces, so they are tested without a HID link or a disk; the
// HID service (hid/) and the storage worker (storage/) implement them.
//
// Every call here is made from the real-time path: it must not wait for I/O,
// must not allocate per call, and reports a full queue by returning false
// (the implementation counts it).
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <span>
#include <string_view>

#include "emask/drivers/clock.hpp"
#include "emask/protocol/hid/blob_chunk.hpp"
#include "emask/protocol/hid/centroid_frame.hpp"
#include "emask/protocol/hid/reply.hpp"

namespace emask::firmware::daemon {

// The time stamps of one tracked frame on its way to the host, all
// CLOCK_MONOTONIC µs: for the latency measurement (docs/firmware.md).
struct FrameTimes {
    std::uint32_t frame_seq = 0;
    drivers::MonotonicUs mid_exposure_us = 0;  // the camera's mid-exposure time
    drivers::MonotonicUs dequeued_us = 0;      // the daemon received the frame from the driver
    drivers::MonotonicUs tracked_us = 0;       // the tracker finished and the reports were queued
    drivers::MonotonicUs written_us = 0;       // the last report of the frame was written to the HID link
};
// Called on the HID thread after a frame's last report was written.
using FrameWrittenHook = std::function<void(const FrameTimes&)>;

// Where tracked frames go to the host (the HID service).
class FrameSink {
public:
    // Queues every part of one frame (make_frame_part's canonical split), or
    // none of them. `dequeued_us` is when the daemon received the camera frame
    // (CLOCK_MONOTONIC), carried along for the latency measurement.
    virtual bool post_frame(const protocol::hid::FrameHeader& header,
                            std::span<const protocol::hid::SpotRecord> spots,
                            drivers::MonotonicUs dequeued_us, drivers::MonotonicUs tracked_us) = 0;

protected:
    ~FrameSink() = default;
};

// Where recorded rows go to the session on disk (the storage worker).
class RecordSink {
public:
    // Appends `text` (whole '\n'-terminated lines) to file `name` of the
    // active session. False when the queue is full, the text is longer than
    // one queue slot (record_slot_bytes()), or no session is open.
    virtual bool append_record(std::string_view name, std::string_view text) = 0;
    virtual std::size_t record_slot_bytes() const noexcept = 0;

protected:
    ~RecordSink() = default;
};

// Where the storage thread sends its answers to host requests (the HID
// service). Not real-time: these calls may wait up to `timeout` for room.
class HostReplySink {
public:
    virtual protocol::hid::ReportSize report_size() const noexcept = 0;
    virtual bool send_reply_wait(const protocol::hid::Reply& reply, std::chrono::milliseconds timeout) = 0;
    virtual bool send_blob_chunk(const protocol::hid::BlobChunk& chunk,
                                 std::chrono::milliseconds timeout) = 0;

protected:
    ~HostReplySink() = default;
};

}  // namespace emask::firmware::daemon
