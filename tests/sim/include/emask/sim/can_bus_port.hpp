// The virtual drive on a real CAN bus: a CanBusPort attaches in-process
// CanNodes (the virtual CiA 402 drive) to a bus opened with the firmware's
// own CAN drivers, e.g. "socketcan:vcan0" inside the kernel-in-the-loop
// guest (docs/testing.md, tier 3). Where the hub (can_hub.hpp) *is* the bus,
// the port is only one participant on a bus the kernel runs, so the hub's
// bus faults (can.drop, can.delay) do not exist here: fault a kernel bus with
// the kernel's tools (ip link set vcan0 down, tc) or the drive's own faults.
//
// One thread reads the bus (the nodes see every frame but their own, with
// the driver's timestamp: SO_TIMESTAMPNS on SocketCAN) and ticks the nodes
// at least every millisecond, so a node needs no locks of its own, as on the
// hub. A send that fails (the interface went down) is counted and logged
// once per outage; the port keeps reading and recovers when the bus does.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "emask/drivers/status.hpp"
#include "emask/sim/can_node.hpp"

namespace emask::sim {

struct CanBusPortOptions {
    std::string url;                     // a drivers::open_can_bus URL, e.g. socketcan:vcan0
    std::string config_key = "can.bus";  // named in errors
};

struct CanBusPortStats {
    std::uint64_t frames_received = 0;  // handed to the nodes
    std::uint64_t frames_sent = 0;      // the nodes' frames the bus took
    std::uint64_t send_failures = 0;    // the nodes' frames the bus refused (interface down, ...)
    std::uint64_t receive_errors = 0;   // reads that failed with something but a timeout
};

class CanBusPort {
public:
    // Opens the bus, attaches `nodes` (attach() here, before the thread
    // starts) and starts the thread. Errors: kInvalidArgument (a null node,
    // no nodes) and drivers::open_can_bus's, e.g. kNotFound naming a missing
    // interface, kDisconnected for one that is down.
    static drivers::Expected<std::unique_ptr<CanBusPort>> start(const CanBusPortOptions& options,
                                                                std::vector<std::shared_ptr<CanNode>> nodes);
    ~CanBusPort();  // stops and joins the thread, closes the bus
    CanBusPort(const CanBusPort&) = delete;
    CanBusPort& operator=(const CanBusPort&) = delete;

    // {"can", url}.
    std::vector<std::pair<std::string, std::string>> endpoints() const;
    CanBusPortStats stats() const noexcept;

    struct Impl;

private:
    explicit CanBusPort(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace emask::sim
