// Finding appliances: real ones by USB VID:PID through hidapi, simulated ones
// by their hidsock socket, and choosing the one a command talks to.
#pragma once

#include <string>
#include <vector>

#include "emask/drivers/status.hpp"

namespace emask::host::device {

struct DeviceEntry {
    std::string url;        // what DeviceClient::connect takes: hidapi:1209:e4a5:SERIAL or hidsock:PATH
    std::string transport;  // "usb" or "sim"
    std::string serial;     // USB serial number string; "" when the device has none (and for sim)
    std::string product;    // USB product string, or "emask-sim"
    std::string path;       // /dev/hidrawN, or the socket path
};

struct DiscoveryOptions {
    // Sockets looked at for simulated appliances; default: the board file's
    // ${EMASK_SIM_DIR:-/tmp/emask-sim}/hid.sock.
    std::vector<std::string> sim_sockets;
    bool include_usb = true;
};

// The default DiscoveryOptions (reads EMASK_SIM_DIR).
DiscoveryOptions default_discovery();

// Every appliance found: hidapi devices 1209:E4A5 (docs/protocol.md §1.1) and
// every sim socket that exists and accepts a connection. A missing hidapi
// backend or no devices is an empty list, not an error. Errors: kIo when
// hidapi cannot enumerate at all (its message).
drivers::Expected<std::vector<DeviceEntry>> list_devices(const DiscoveryOptions& options);

// What a user names on the command line: `--device URL` (taken as given),
// else `--serial S` (the USB device with that serial), else $EMASK_DEVICE,
// else the only appliance found. Errors: kNotFound "no appliance found
// (looked for USB 1209:e4a5 and SOCKETS; is it plugged in? is emask-sim
// running?)"; kNotFound naming the serial and the serials present;
// kInvalidArgument "N appliances found (LIST): choose one with --device or
// --serial".
struct DeviceSelector {
    std::string url;
    std::string serial;
};
drivers::Expected<std::string> resolve_device(const DeviceSelector& selector,
                                              const DiscoveryOptions& options);

}  // namespace emask::host::device
