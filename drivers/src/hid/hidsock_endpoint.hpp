// Both ends of the HID link over the simulator's socket (hidsock:PATH;
// records in emask/protocol/sim/hid_wire.hpp, behaviour in docs/sim/hid.md).
//
// The hub at PATH (emask-sim's VirtualHidLink) models the USB side; this
// backend makes each end behave like the real one it stands in for:
//   device side (like hidg:, f_hid):
//     - one IN report in flight: send() returns once the report is handed
//       over; the next send() waits (at most its timeout) until the hub says
//       the host polled it (kCollected), else kTimeout;
//     - no host end attached, or the virtual cable out (hid.unplug): send()
//       fails at once with kDisconnected, state kNoPeer (f_hid's ESHUTDOWN);
//       receive() just finds nothing (kTimeout), as read() on /dev/hidgN does;
//     - the simulator gone (EOF): state kDown; send()/receive() reconnect at
//       most every reopen_interval_ms.
//   host side (like hidapi:):
//     - N is learnt from the link when opening (hidapi reads the descriptor);
//       a URL size that disagrees is kProtocol;
//     - opening with no device end, or with the cable out, is kNotFound;
//     - the device vanishing (unplug, appliance exits) closes the link: the
//       endpoint is kDown, calls return kDisconnected, and it reconnects at
//       most every reopen_interval_ms, refusing a device of another N.
//     - send(): one Output report in flight; waits for the hub to pass the
//       previous one to the device (which holds at most 4 unread).
// fd() is the socket: POLLIN means receive() has something (reports that
// send() had to read past are kept locally and a kWake record is echoed by
// the hub so the socket stays readable); POLLOUT is always set, so a poll
// loop should still give send() a timeout.
#pragma once

#include <cstdint>
#include <memory>
#include <string_view>

#include "emask/drivers/hid_endpoint.hpp"
#include "emask/drivers/hid_url.hpp"

namespace emask::drivers {

struct HidSockOptions {
    // How often, at most, a lost link is connected again.
    std::int32_t reopen_interval_ms = 500;
    // How long connecting waits for the hub's Welcome and first kLink record.
    std::int32_t connect_timeout_ms = 2000;
};

// Reports an end keeps locally at most: the hub's host queue (hidraw's 64)
// and device OUT queue (f_hid's 4) must not exceed it.
inline constexpr std::size_t kHidSockLocalQueueReports = 64;

// Connects to the hub at `url.path` as `side`. Errors: kInvalidArgument (a
// path too long for a Unix socket; on the device side a 64-byte URL is a
// full-speed link, 1024 high speed); kNotFound (nothing listening at the
// path: "is emask-sim running?"; host side: no device end attached, or the
// cable is out); kProtocol (not a hidsock socket, the role is taken, the
// device's N differs from the URL's); kTimeout (no answer in time); kIo.
Expected<std::unique_ptr<HidEndpoint>> open_hidsock_endpoint(const HidSockUrl& url, HidSide side,
                                                             std::string_view config_key,
                                                             const HidSockOptions& options = {});

}  // namespace emask::drivers
