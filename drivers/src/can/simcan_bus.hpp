// The simcan backend of CanBus ("simcan:/run/emask-sim/can.sock"): a
// participant on emask-sim's userspace CAN bus (docs/sim/can.md).
//
// One Unix SOCK_SEQPACKET connection to the bus hub, opened with the
// simulator handshake (service simcan, role peer), non-blocking, close-on-exec.
// Each 32-byte record carries one frame (protocol/sim/can_wire.hpp). It
// behaves like the SocketCAN backend, as far as a bus without a controller
// can:
//   - the hub stamps every frame with the CLOCK_MONOTONIC time it was on the
//     bus; receive() hands that stamp on unchanged;
//   - the hub echoes our own frames flagged kOwn; they are delivered (marked
//     `own`) only after set_receive_own(true), like CAN_RAW_RECV_OWN_MSGS;
//   - exact-id filters with the same masks as CAN_RAW_FILTER, applied here
//     to each record as it is read (so fd() may poll readable for a frame the
//     filters then discard: receive(0) then says kTimeout);
//   - rx_dropped is the hub's count of frames it discarded because our socket
//     buffer was full (the SO_RXQ_OVFL equivalent), carried in every record;
//   - a full socket buffer towards the hub is retried with the SocketCAN
//     backoff (TxRetryPolicy) and then reported as kBusy;
//   - the hub going away reads as kDisconnected on the next send/receive.
// No error frames: the simulated bus has no controller to report them, so
// state() stays error-active.
#pragma once

#include <memory>
#include <string_view>

#include "emask/drivers/can_bus.hpp"
#include "emask/drivers/device_url.hpp"
#include "emask/drivers/socketcan.hpp"

namespace emask::drivers {

struct SimCanOptions {
    TxRetryPolicy tx_retry;         // when the hub does not drain our frames
    int connect_timeout_ms = 2000;  // for the Welcome
};

// Opens `url` (scheme simcan, one field: the socket path). Errors:
// kInvalidArgument (no path, or longer than a Unix socket address allows);
// kNotFound (nothing listening there: "is emask-sim running?");
// kPermission; kProtocol (not a simcan socket, or refused by the simulator);
// kTimeout (no Welcome in time); kIo. Every message names the URL and
// `config_key`.
Expected<std::unique_ptr<CanBus>> open_simcan_bus(const DeviceUrl& url, std::string_view config_key,
                                                  const SimCanOptions& options = {});

}  // namespace emask::drivers
