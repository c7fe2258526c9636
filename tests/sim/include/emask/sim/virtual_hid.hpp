// VirtualHidLink: the simulated USB cable between the appliance's f_hid
// gadget and the host's hidraw node (docs/sim/hid.md).
//
// It listens at one hidsock socket (SimService::kHid) and takes one device
// end (emaskd's `hidsock:PATH` HidEndpoint) and one host end (the emask CLI's
// `hidsock:PATH`); a second of either is refused with kRoleTaken. It carries
// the exact report bytes and models what the real link does with them:
//   - IN (device to host): the host controller polls once per bInterval
//     (full speed 1 ms, high speed 125 us by default); the device has one IN
//     buffer in flight, so its next send waits for that poll;
//   - the host end is hidraw: it keeps at most 64 unread reports and drops
//     new ones when full (counted), so a host that does not read never stalls
//     the device and nothing queues forever;
//   - OUT (host to device): polled at the same interval; the device end has 4
//     OUT requests (f_hid), and while all 4 hold unread reports the host's
//     report waits in its one OUT slot (the host's send times out);
//   - no host end: the device's send fails like ESHUTDOWN (kDisconnected);
//   - fault hid.unplug (world.faults.hid_unplugged): the host end is cut off
//     (device gone) and the device sees no host, until hid.replug.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "emask/drivers/status.hpp"
#include "emask/sim/world.hpp"

namespace emask::sim {

struct VirtualHidLinkOptions {
    // The Unix socket path of the link (the URL on both ends is hidsock:PATH).
    std::string socket_path;
    // bInterval of the interrupt endpoints in microseconds; 0 = by the
    // device's speed: 1000 us at full speed (64-byte reports), 125 us at high
    // speed (1024-byte reports).
    std::uint32_t interval_us = 0;
    // Unread IN reports the host end keeps before dropping new ones (hidraw:
    // 64), 1..64.
    std::uint32_t host_queue_reports = 64;
    // OUT reports the device end holds unread before the bus NAKs (f_hid: 4), 1..64.
    std::uint32_t device_out_queue_reports = 4;
    // How often the link looks at the hid.unplug / hid.replug faults while
    // idle, in microseconds (it also looks on every event).
    std::uint32_t fault_poll_us = 2000;
};

// Counters, all since start().
struct VirtualHidLinkStats {
    std::uint64_t device_connects = 0;         // device ends accepted (and configured)
    std::uint64_t host_connects = 0;           // host ends that got a working link
    std::uint64_t host_refused_no_device = 0;  // host ends turned away: no device, or unplugged
    std::uint64_t connections_refused = 0;     // handshakes refused (role taken, wrong service, bad hello)
    std::uint64_t protocol_errors = 0;         // ends dropped for a malformed or unexpected record
    std::uint64_t in_reports_sent = 0;         // IN reports the device end handed over
    std::uint64_t in_reports_delivered = 0;    // polled and queued for the host end
    std::uint64_t in_reports_dropped_host_full = 0;  // polled, but the host's 64 were unread: dropped
    std::uint64_t in_reports_discarded = 0;          // sent for a link that had changed (no host, unplugged)
    std::uint64_t out_reports_sent = 0;              // OUT reports the host end handed over
    std::uint64_t out_reports_delivered = 0;         // passed to the device end
    std::uint64_t out_polls_nak = 0;                 // OUT polls NAKed: the device's 4 were unread
    std::uint64_t out_reports_discarded = 0;         // sent for a link that had changed
    std::uint64_t host_queue_max_reports = 0;        // the deepest the host's queue got
    std::uint64_t unplugs = 0;
    std::uint64_t replugs = 0;
    std::uint32_t link_generation = 0;  // bumped on every link change
};

class VirtualHidLink {
public:
    // Listens at options.socket_path and starts the link's thread. Errors:
    // kInvalidArgument (no path, queue sizes outside 1..64, interval above
    // 1 s); the SimListener's (kBusy when another simulator listens there,
    // kPermission, kIo).
    static drivers::Expected<std::unique_ptr<VirtualHidLink>> start(World& world,
                                                                    const VirtualHidLinkOptions& options);
    ~VirtualHidLink();  // stops and joins the thread, closes both ends, removes the socket
    VirtualHidLink(const VirtualHidLink&) = delete;
    VirtualHidLink& operator=(const VirtualHidLink&) = delete;

    // {"hid", PATH}
    std::vector<std::pair<std::string, std::string>> endpoints() const;
    VirtualHidLinkStats stats() const;
    bool device_attached() const noexcept;  // a configured device end is connected
    bool host_attached() const noexcept;    // a host end holds a working link

    class Impl;

private:
    explicit VirtualHidLink(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace emask::sim
