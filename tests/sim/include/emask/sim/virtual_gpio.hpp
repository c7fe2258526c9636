// The virtual GPIO chip of emask-sim (docs/sim/gpio.md): a simgpio socket
// that the firmware's simgpio backend (drivers/src/gpio/simgpio_chip.cpp)
// talks to as if it were a GPIO character device.
//
// The chip "simgpio0" [emask-sim] has the six named lines of the sim board
// at offsets 0..5 (world.hpp line_name(): ESTOP, START_BUTTON, STROBE,
// LIGHT_ENABLE, PROJECTOR_ENABLE, STATUS_LED) and `spare_lines` unnamed
// lines after them, as a real chip has pins nobody wired. Requests are
// exclusive. An output's level goes to world.gpio (physical level, stamped
// when the simulator applied it); a change of a line in world.gpio (tests
// and faults set the inputs) becomes an edge event, stamped with the time
// given to GpioWorld::set_level, for every request with edge events on it.
// A released output (or the output of a client that went away) falls to
// low: the sim board has pull-downs on its outputs, so when the firmware
// dies the lights go dark, which is what a safety review wants to see.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "emask/drivers/status.hpp"
#include "emask/sim/world.hpp"

namespace emask::sim {

struct VirtualGpioOptions {
    // The simgpio socket (board URL simgpio:PATH). Created with its parent
    // folder; removed when the VirtualGpio is destroyed.
    std::string socket_path = "/run/emask-sim/gpio.sock";
    // Unnamed lines after the six named ones (offsets 6, 7, ...), 0..58
    // (the chip has at most 64 lines).
    // They are in no world: an output keeps its level here, an input reads
    // its bias (pull-up: high, otherwise low).
    std::uint32_t spare_lines = 2;
    std::string label = "emask-sim";  // as gpiodetect shows it; at most 31 bytes
    // At most this many client connections at once (each requested line
    // uses one, plus one per open chip); more are refused in the handshake.
    std::uint32_t max_connections = 64;
    // How long one connecting client may take to send its Hello. The
    // handshake is done on the server thread, so this bounds the stall
    // (only a slow client causes one). 1 s: under emulation (the kernel
    // tier's guest on a busy machine) a client's Hello took over 100 ms.
    int hello_timeout_ms = 1000;
};

struct VirtualGpioStats {
    std::uint64_t connections = 0;      // accepted (handshake passed)
    std::uint64_t refused = 0;          // failed the handshake or over max_connections
    std::uint64_t malformed = 0;        // clients disconnected for a malformed or unexpected record
    std::uint64_t requests = 0;         // line requests granted
    std::uint64_t events_sent = 0;      // edge events delivered to clients' sockets
    std::uint64_t events_dropped = 0;   // edge events not delivered: the client's socket buffer was full
    std::uint64_t inbox_overflows = 0;  // world changes lost before the server thread saw them
};

class VirtualGpio {
public:
    // Listens on options.socket_path and starts the server thread. Adds one
    // listener to world.gpio (it outlives this object harmlessly). Errors:
    // kInvalidArgument (spare_lines out of range, label too long, a path a
    // Unix socket cannot have or a non-socket file in the way), kBusy
    // (another simulator serves that path), kPermission, kIo — each naming
    // the path.
    static drivers::Expected<std::unique_ptr<VirtualGpio>> start(World& world,
                                                                 const VirtualGpioOptions& options);
    ~VirtualGpio();  // stops and joins the thread, closes every client, removes the socket file
    VirtualGpio(const VirtualGpio&) = delete;
    VirtualGpio& operator=(const VirtualGpio&) = delete;

    // {{"gpio", socket_path}}
    std::vector<std::pair<std::string, std::string>> endpoints() const;
    VirtualGpioStats stats() const;

    struct Impl;

private:
    explicit VirtualGpio(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace emask::sim
