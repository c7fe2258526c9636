// The userspace CAN bus of emask-sim (docs/sim/can.md): the bus itself.
//
// A simcan socket (SimListener, service simcan) that any number of
// participants connect to: the firmware's simcan backend, emask-hw, test
// peers. In-process participants (the virtual drive) are CanNodes attached
// at start. Every frame one participant sends reaches every other one with
// a single bus timestamp, in the order the hub took them, and comes back to
// its sender flagged as its own (the SocketCAN echo). Faults (world.faults):
//   can.drop PCT   each frame is lost for every receiver with that
//                  probability (one draw per frame, as a real bus loses a
//                  frame for everyone); its sender still gets the echo;
//   can.delay MS   every frame appears on the bus MS later, order kept.
// A participant whose socket buffer is full loses that frame alone (counted,
// and reported to it in rx_dropped like SO_RXQ_OVFL): a slow reader never
// stalls the bus. A participant that sends garbage is disconnected, with
// the reason logged, and the others carry on.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "emask/drivers/status.hpp"
#include "emask/sim/can_node.hpp"
#include "emask/sim/world.hpp"

namespace emask::sim {

struct CanHubOptions {
    std::string path;      // the simcan socket, e.g. /tmp/emask-sim/can.sock (board: simcan:PATH)
    std::string log_path;  // candump -L log of every frame on the bus ("" = none), see docs/sim/can.md
    std::string log_interface = "simcan";  // the interface name in log lines
    std::size_t max_peers = 16;            // socket participants; more are refused in the Welcome
    // SO_SNDBUF of each participant's connection, in bytes: how many frames
    // a participant that does not read can fall behind before it loses
    // frames (about 270 records at the kernel's 212992-byte default, each
    // record costs ~768 bytes of buffer). 0 = the kernel default.
    int peer_send_buffer_bytes = 0;
    // Frames waiting out can.delay (or the current poll round); a frame
    // beyond it is lost for everyone and counted in queue_overflows. 4096
    // frames is 4 s of a 1 kHz bus.
    std::size_t queue_capacity = 4096;
};

struct CanHubStats {
    std::uint64_t frames_sent = 0;       // frames participants and nodes put on the bus
    std::uint64_t frames_lost = 0;       // lost for every receiver by can.drop
    std::uint64_t frames_delivered = 0;  // records and on_frame() calls to receivers (not echoes)
    std::uint64_t rx_overflows = 0;      // frames a participant lost to its full socket buffer
    std::uint64_t queue_overflows = 0;   // frames lost because the hub's queue was full
    std::uint64_t peers_accepted = 0;
    std::uint64_t peers_dropped_for_garbage = 0;  // disconnected for sending something invalid
    std::uint64_t peers_connected = 0;            // right now
};

class CanHub {
public:
    // Listens at options.path, opens the log, attaches `nodes` (each gets
    // attach() here, before the hub thread starts) and starts the accept and
    // bus threads. Errors: kInvalidArgument (empty path, a null node,
    // queue_capacity 0) and SimListener::listen's (kBusy when
    // another simulator answers at the path, ...); the log file's errno
    // (kPermission, kNotFound, kIo) naming it. Every message names the path.
    static drivers::Expected<std::unique_ptr<CanHub>> start(World& world, const CanHubOptions& options,
                                                            std::vector<std::shared_ptr<CanNode>> nodes = {});
    ~CanHub();  // stops and joins; participants read end-of-file; removes the socket file
    CanHub(const CanHub&) = delete;
    CanHub& operator=(const CanHub&) = delete;

    // {"can", path} and, with a log, {"can-log", log_path}.
    std::vector<std::pair<std::string, std::string>> endpoints() const;

    CanHubStats stats() const noexcept;
    // The reason the last participant was disconnected for garbage ("" = none).
    std::string last_garbage_reason() const;

    struct Impl;

private:
    explicit CanHub(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace emask::sim
