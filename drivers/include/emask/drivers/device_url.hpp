// Device URLs: how a board config names a backend and its device.
//
//   scheme:rest      e.g. socketcan:can0, simcan:/run/emask/can.sock,
//                    rtu:/dev/ttyUSB0:115200:8N1:1, tcp:127.0.0.1:1502:1,
//                    hidg:/dev/hidg0, hidapi:1209:e4a5[:serial], v4l2:/dev/video0,
//                    libcamera:0, gpiod:gpiochip0, simgpio:/run/emask/gpio.sock
//
// The scheme picks the backend at run time (never #if); the rest is split
// on ':' into fields the backend interprets. A path may itself not contain
// ':' (Unix socket and device paths do not in practice).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "emask/drivers/status.hpp"

namespace emask::drivers {

struct DeviceUrl {
    std::string text;                 // the URL as written, for messages
    std::string scheme;               // before the first ':'
    std::vector<std::string> fields;  // the rest, split on ':'

    // Field i, or `fallback` when absent or empty.
    std::string field(std::size_t i, std::string_view fallback = {}) const;
};

// Parses "scheme:field[:field...]". Errors (kInvalidArgument): empty text, no
// scheme, a scheme with characters outside [a-z0-9+-], or no field at all.
// `what` names the config key for the message, e.g. "devices.can".
Expected<DeviceUrl> parse_device_url(std::string_view text, std::string_view what);

// Parses a decimal integer field in [min, max]; the message names `what`.
Expected<long long> parse_int_field(std::string_view text, long long min, long long max,
                                    std::string_view what);

// Parses a hexadecimal field (no 0x prefix needed) in [0, max].
Expected<unsigned long long> parse_hex_field(std::string_view text, unsigned long long max,
                                             std::string_view what);

}  // namespace emask::drivers
