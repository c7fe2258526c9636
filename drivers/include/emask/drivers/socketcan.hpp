// The SocketCAN backend of CanBus ("socketcan:can0") and its pure helpers.
//
// One CAN_RAW socket, non-blocking, close-on-exec, held by a UniqueFd:
//   - error frames on (CAN_RAW_ERR_FILTER, every class but bus-error, which
//     floods), decoded into CanRx::error and CanBus::state();
//   - SO_TIMESTAMPNS: the kernel stamps each frame at reception with
//     CLOCK_REALTIME; we convert it to CLOCK_MONOTONIC right after recvmsg()
//     (realtime_to_monotonic_us) so it compares with camera and GPIO times.
//     SIOCGSTAMP is not used (racy after the read). One bus's stamps never
//     decrease (the conversion's own jitter is clamped).
//   - SO_RXQ_OVFL: frames the socket queue dropped are counted in rx_dropped;
//   - exact-id filters with CAN_EFF_FLAG|CAN_RTR_FLAG in the mask (a mask of
//     0x7FF alone also passes extended frames), so SYNC (0x080) and EMCY
//     (0x080 + node) never alias;
//   - own frames (CAN_RAW_RECV_OWN_MSGS) on request, recognised by MSG_CONFIRM;
//     on a controller that echoes at TX-complete their timestamp is when the
//     frame left the wire;
//   - ENOBUFS (the TX queue, txqueuelen 10 by default, is full: write() fails
//     at once rather than blocking) is retried with bounded exponential
//     backoff (TxRetryPolicy); an ENOBUFS that never clears usually means
//     bus-off, error-passive or no other node ACKing, which the message says.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "emask/drivers/can_bus.hpp"
#include "emask/drivers/device_url.hpp"

namespace emask::drivers {

// Bounded retry of a send that failed with ENOBUFS.
struct TxRetryPolicy {
    int max_retries = 8;                   // then send() fails with kBusy
    std::uint32_t first_backoff_us = 100;  // doubled on each retry ...
    std::uint32_t max_backoff_us = 2000;   // ... up to this
};

// The wait before retry number `retry` (0-based): first * 2^retry, capped.
std::uint32_t tx_backoff_us(const TxRetryPolicy& policy, int retry) noexcept;

// The longest send() can block in retries under `policy`, in µs.
std::uint64_t tx_backoff_budget_us(const TxRetryPolicy& policy) noexcept;

struct SocketCanOptions {
    std::uint32_t error_classes = can_err::kAllClasses & ~can_err::kBusError;  // CAN_RAW_ERR_FILTER
    TxRetryPolicy tx_retry;
};

// A kernel receive timestamp (CLOCK_REALTIME, ns) as CLOCK_MONOTONIC µs,
// given both clocks read just after the frame was dequeued. The frame's age
// is preserved; a negative age (realtime stepped back between the stamp and
// the read) counts as 0, so the result is never later than `now_monotonic_ns`.
// An NTP step that happens between the stamp and the read shifts the result
// by the step; we read both clocks right after recvmsg, so that window is
// microseconds wide.
MonotonicUs realtime_to_monotonic_us(std::int64_t frame_realtime_ns, std::int64_t now_realtime_ns,
                                     std::int64_t now_monotonic_ns) noexcept;

// A raw CAN filter as struct can_filter holds it.
struct RawCanFilter {
    std::uint32_t can_id = 0;
    std::uint32_t can_mask = 0;
};

// Exact-id filters for `ids` (kCanEffFlag marks 29-bit ids): the mask covers
// the whole id plus CAN_EFF_FLAG and CAN_RTR_FLAG. Errors: kInvalidArgument
// naming the first id that does not fit its format or carries RTR/ERR flags.
Expected<std::vector<RawCanFilter>> exact_id_filters(std::span<const std::uint32_t> ids);

// The message for a missing interface, naming it, the URL and its config key:
// "no such CAN interface can0 (bus.can = socketcan:can0; is the interface up?
// see boards/README.md)".
std::string no_such_can_interface_message(std::string_view ifname, std::string_view url,
                                          std::string_view config_key);

// Opens `url` (scheme socketcan, one field: the interface). Errors:
// kInvalidArgument (no or too long interface name); kNotFound (no such
// interface: the message names it and `config_key`); kUnsupported (the
// interface is not a CAN device, or the kernel has no CAN_RAW); kDisconnected
// (the interface is down); kPermission; kIo.
Expected<std::unique_ptr<CanBus>> open_socketcan_bus(const DeviceUrl& url, std::string_view config_key,
                                                     const SocketCanOptions& options = {});

}  // namespace emask::drivers
