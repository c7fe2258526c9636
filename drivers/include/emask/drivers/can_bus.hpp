// CanBus: one classic-CAN endpoint (send, timestamped receive, error reports).
//
// Backends, chosen by the URL scheme at run time (never #if):
//   socketcan:IFACE   a raw SocketCAN socket on IFACE (can0, vcan0), see socketcan.hpp
//   simcan:PATH       emask-sim's userspace bus over a Unix socket (docs/sim/can.md)
//   (MemoryCanNetwork in can_bus_memory.hpp: an in-process bus for tests; it
//    has no URL because its peers live in the same process)
//
// Every backend reports, in one stream from receive():
//   - data frames that pass the exact-id filters, each with the time it was
//     received on the bus clock (now_us());
//   - error frames (CAN_RAW_ERR_FILTER on SocketCAN), decoded into CanError,
//     which also drive state() (error-active / warning / passive / bus-off);
//   - optionally our own sent frames (`own`), whose timestamp is when the
//     controller finished sending them (SocketCAN echo) — used to time SYNC.
//
// Not thread-safe: one thread owns a CanBus (the firmware's poll loop).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "emask/drivers/can_error.hpp"
#include "emask/drivers/clock.hpp"
#include "emask/drivers/status.hpp"
#include "emask/protocol/canopen/frame.hpp"

namespace emask::drivers {

// Layout-compatible with struct can_frame (protocol/canopen/frame.hpp).
using CanFrame = emask::protocol::canopen::CanFrame;

static_assert(kCanEffFlag == emask::protocol::canopen::kCanEffFlag);
static_assert(kCanRtrFlag == emask::protocol::canopen::kCanRtrFlag);
static_assert(kCanErrFlag == emask::protocol::canopen::kCanErrFlag);

// One received item: a data frame, or an error frame (error has a value).
struct CanRx {
    CanFrame frame{};               // as received; an error frame has kCanErrFlag in can_id
    MonotonicUs timestamp_us = 0;   // receive time, CLOCK_MONOTONIC µs (the bus clock)
    bool own = false;               // our own frame coming back (only with set_receive_own)
    std::optional<CanError> error;  // set iff this is an error frame

    bool is_error() const noexcept { return error.has_value(); }
};

// Counters every backend keeps; none ever wraps in practice (64 bit).
struct CanBusStats {
    std::uint64_t frames_sent = 0;
    std::uint64_t frames_received = 0;  // data frames handed to the caller (incl. own)
    std::uint64_t error_frames = 0;     // error frames handed to the caller
    std::uint64_t rx_dropped = 0;       // lost before we read them (socket queue overflow)
    std::uint64_t tx_retries = 0;       // sends retried after a full TX queue (ENOBUFS)
    std::uint64_t tx_failed = 0;        // sends given up
};

class CanBus {
public:
    virtual ~CanBus() = default;
    CanBus() = default;
    CanBus(const CanBus&) = delete;
    CanBus& operator=(const CanBus&) = delete;

    // The URL it was opened with (for messages).
    virtual const std::string& url() const noexcept = 0;

    // Queue one frame for transmission. Errors: kInvalidArgument (an id or
    // length a classic CAN frame cannot carry, or kCanErrFlag set); kBusy when
    // the TX queue stayed full through the bounded retries (ENOBUFS: no ACK,
    // error-passive or a short txqueuelen); kDisconnected when the bus is off
    // or the interface went down; kIo otherwise.
    virtual Status send(const CanFrame& frame) = 0;

    // The next received frame or error report, waiting at most timeout_us
    // (0 = do not wait). Errors: kTimeout when nothing arrived in time;
    // kDisconnected when the interface (or the simulator) went away;
    // kProtocol when the simulator sent a malformed record (simcan); kIo otherwise.
    virtual Expected<CanRx> receive(std::int64_t timeout_us) = 0;

    // A file descriptor that polls readable (POLLIN) when receive(0) would
    // return a frame, for the caller's poll loop; -1 when the backend has none
    // (the memory bus, which runs on simulated time).
    virtual int fd() const noexcept = 0;

    // Pass only data frames whose id equals one of `ids` exactly (kCanEffFlag
    // set for extended ids; the match includes the EFF and RTR flags, so an
    // 11-bit filter never passes an extended or remote frame); an empty span
    // passes every frame. Error frames always pass. Replaces earlier filters. Errors: kInvalidArgument for an
    // id out of range; kIo.
    virtual Status set_filters(std::span<const std::uint32_t> ids) = 0;

    // Also deliver our own sent frames (marked `own`), subject to the filters.
    virtual Status set_receive_own(bool enable) = 0;

    // The bus clock receive timestamps are on: CLOCK_MONOTONIC µs for real
    // backends, the simulated clock for the memory bus.
    virtual MonotonicUs now_us() const noexcept = 0;

    // The controller state implied by the error frames seen so far.
    virtual CanBusState state() const noexcept = 0;

    virtual CanBusStats stats() const noexcept = 0;
};

// Opens the backend named by `url` ("socketcan:can0", ...). `config_key` names
// where the URL came from (e.g. "bus.can") for messages. Errors:
// kInvalidArgument (malformed URL, unknown scheme), kUnsupported (no SocketCAN
// in this kernel), and the backend's own (socketcan.hpp: kNotFound for a
// missing interface, ...; simcan_bus.hpp: kNotFound when no simulator listens,
// kProtocol when the path is not a simcan socket, ...).
Expected<std::unique_ptr<CanBus>> open_can_bus(std::string_view url, std::string_view config_key);

// A classic CAN data frame. Errors: kInvalidArgument when `id` does not fit
// (11 bit, or 29 bit with kCanEffFlag) or data is longer than 8 bytes.
Expected<CanFrame> make_can_frame(std::uint32_t id, std::span<const std::uint8_t> data);

// Checks that `frame` is a sendable classic data frame (id range, len <= 8,
// no kCanErrFlag). Errors: kInvalidArgument naming the problem.
Status validate_can_frame(const CanFrame& frame);

}  // namespace emask::drivers
