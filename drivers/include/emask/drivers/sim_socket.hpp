// Client side of the simulator's sockets: connect to a Unix SOCK_SEQPACKET
// socket of emask-sim and do the Hello/Welcome handshake
// (emask/protocol/sim/hello.hpp, docs/protocol-sim.md). Used by every sim
// backend (simcan, simgpio, simcam, hidsock), so that they all fail the same
// clear way when the path is wrong or the simulator is not running.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "emask/drivers/status.hpp"
#include "emask/drivers/unique_fd.hpp"
#include "emask/protocol/sim/hello.hpp"

namespace emask::drivers {

// Connects to `path` and introduces itself as `role` of `service`, waiting
// at most timeout_ms for the Welcome. `what` names the URL and config key for
// messages, e.g. "simcan:/run/emask-sim/can.sock (can.bus)". The returned fd
// is non-blocking and close-on-exec. Errors: kInvalidArgument (path longer
// than a Unix socket address allows); kNotFound (nothing at `path`, or nobody
// listening: "is emask-sim running?"); kPermission; kProtocol (not a simulator
// socket, or a Welcome that refuses us: wrong service, version or role taken,
// with the server's reason); kTimeout (no Welcome in time); kIo.
Expected<UniqueFd> connect_sim_socket(std::string_view path, protocol::sim::SimService service,
                                      protocol::sim::SimRole role, std::string_view what,
                                      int timeout_ms = 2000);

// Sends one record. Never raises SIGPIPE. Errors: kTimeout (the socket
// buffer stayed full for timeout_ms; 0 = do not wait), kDisconnected (peer
// closed), kIo.
Status send_sim_record(int fd, std::span<const std::uint8_t> record, int timeout_ms);

// Receives one record into `buffer`, waiting at most timeout_ms (-1 = no
// limit, 0 = do not wait). Returns its length. Errors: kTimeout;
// kDisconnected (peer closed: end of file); kProtocol (the record was longer
// than `buffer`: it is consumed and dropped); kIo.
Expected<std::size_t> receive_sim_record(int fd, std::span<std::uint8_t> buffer, int timeout_ms);

}  // namespace emask::drivers
