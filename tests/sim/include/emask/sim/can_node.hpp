// A CAN participant that lives inside emask-sim (the virtual drive), attached
// to the userspace bus hub (can_hub.hpp). The hub calls every method from its
// one thread, so a node needs no locks of its own for bus traffic.
#pragma once

#include <functional>

#include "emask/drivers/clock.hpp"
#include "emask/protocol/canopen/frame.hpp"

namespace emask::sim {

using protocol::canopen::CanFrame;

// Puts a frame on the bus now, as this node. It reaches every other
// participant (subject to the bus faults) with the hub's timestamp.
using CanSend = std::function<void(const CanFrame& frame)>;

class CanNode {
public:
    virtual ~CanNode() = default;
    // Called once when attached, before any other call.
    virtual void attach(CanSend send) = 0;
    // A frame another participant sent, at bus time t_us (CLOCK_MONOTONIC µs).
    virtual void on_frame(const CanFrame& frame, drivers::MonotonicUs t_us) = 0;
    // Called at least every 1 ms of real time (the physics tick) and after
    // every on_frame(); the node may send from here.
    virtual void tick(drivers::MonotonicUs now_us) = 0;
};

}  // namespace emask::sim
