// The URLs of the HID backends (hid_endpoint.hpp), parsed into fields.
//
//   hidg:/dev/hidgN[:64|1024]    report size N defaults to kDefaultHidgReportSize
//   hidapi:VID:PID[:SERIAL]      VID, PID hexadecimal (1209, 0x1209); SERIAL the
//                                USB serial number string, matched exactly
//   hidsock:PATH[:64|1024]       the simulator's virtual HID link (docs/sim/hid.md):
//                                PATH the Unix socket of emask-sim's VirtualHidLink.
//                                Device side: N (default 1024 = high speed, 64 = full
//                                speed). Host side: N is learnt from the link, as
//                                hidapi learns it from the descriptor; when given it
//                                must match the device's
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "emask/drivers/status.hpp"
#include "emask/protocol/hid/report.hpp"

namespace emask::drivers {

// The gadget script's default (`emask-gadget up`, high speed) uses 1024-byte
// reports; a full-speed gadget (`--speed full`) needs hidg:/dev/hidg0:64.
inline constexpr emask::protocol::hid::ReportSize kDefaultHidgReportSize =
    emask::protocol::hid::ReportSize::kHighSpeed;

struct HidgUrl {
    std::string url;   // as written, for messages
    std::string path;  // absolute, e.g. /dev/hidg0
    emask::protocol::hid::ReportSize report_size = kDefaultHidgReportSize;
};

// Parses "hidg:PATH[:SIZE]". Errors (kInvalidArgument, the message names
// `config_key` and the URL): another scheme; a path that is not absolute; a
// size other than 64 or 1024; more fields.
Expected<HidgUrl> parse_hidg_url(std::string_view url, std::string_view config_key);

struct HidApiUrl {
    std::string url;  // as written, for messages
    std::uint16_t vendor_id = 0;
    std::uint16_t product_id = 0;
    std::string serial;  // empty: the first matching device
};

// Parses "hidapi:VID:PID[:SERIAL]". Errors (kInvalidArgument): another
// scheme; a VID or PID that is missing, not hexadecimal, above 0xffff or 0
// (hidapi would take 0 as "any"); a serial containing ':' (more fields).
Expected<HidApiUrl> parse_hidapi_url(std::string_view url, std::string_view config_key);

struct HidSockUrl {
    std::string url;                                              // as written, for messages
    std::string path;                                             // the simulator's socket
    std::optional<emask::protocol::hid::ReportSize> report_size;  // absent when not written
};

// Parses "hidsock:PATH[:SIZE]". Errors (kInvalidArgument): another scheme; an
// empty path; a size other than 64 or 1024; more fields.
Expected<HidSockUrl> parse_hidsock_url(std::string_view url, std::string_view config_key);

// "1209:e4a5": lowercase, four hex digits each, as udev and lsusb print them.
std::string format_usb_id(std::uint16_t vendor_id, std::uint16_t product_id);

}  // namespace emask::drivers
