// HidEndpoint: one end of the emask USB-HID link, one whole report at a time.
//
// Both ends implement the same interface, so the firmware, the host CLI and
// the tests do not care which backend they hold. Backends, chosen at run time
// by the URL scheme (never #if):
//
//   device side (the appliance, emaskd) — sends Input reports, receives Output
//     hidg:/dev/hidgN[:64|1024]   the f_hid gadget node (hidg_endpoint.hpp)
//     hidsock:PATH[:64|1024]      exact report bytes over emask-sim's virtual HID
//                                 link (src/hid/hidsock_endpoint.hpp, docs/sim/hid.md)
//   host side (the emask CLI) — sends Output reports, receives Input
//     hidapi:VID:PID[:SERIAL]     hidapi 0.13.1, hidraw backend (hidapi_endpoint.hpp)
//     hidsock:PATH[:64|1024]      the other end of that link (N learnt from it)
//
// A report is exactly N = report_bytes() bytes *including* byte 0, the Report
// ID, in both directions and on both sides (docs/protocol.md §1.1). No backend
// strips or adds the ID byte: what one side sends is what the other receives.
//
// Timeouts are in milliseconds with hidapi's meaning: -1 waits as long as it
// takes, 0 does not wait, > 0 waits at most that long.
//
// Not thread-safe: one thread owns an endpoint (the firmware's HID I/O loop,
// or the host's reader), because a lost device is reopened from inside send()
// and receive().
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "emask/drivers/status.hpp"
#include "emask/protocol/hid/report.hpp"

namespace emask::drivers {

using emask::protocol::hid::ReportSize;

// Which end of the link: it decides which reports an endpoint may send.
enum class HidSide : std::uint8_t {
    kDevice,  // the appliance: sends Input reports (CentroidFrame, Status, Reply, BlobChunk)
    kHost,    // the computer: sends Output reports (Command)
};

const char* to_string(HidSide side) noexcept;

enum class HidLinkState : std::uint8_t {
    kUp,      // open; the last transfer (if any) went through
    kNoPeer,  // open, but nobody is on the other end: device side, the host has not
              // configured the gadget or went away (ESHUTDOWN); a socket peer closed
    kDown,    // nothing open: the node or device vanished (UDC unbound, unplugged).
              // send()/receive() look for it again, at most every reopen interval.
};

const char* to_string(HidLinkState state) noexcept;

// Counters every backend keeps (64 bit: they never wrap in practice).
struct HidEndpointStats {
    std::uint64_t reports_sent = 0;           // handed to the kernel in full
    std::uint64_t reports_not_delivered = 0;  // send() gave up: timeout (the peer is not reading),
                                              // no host (ESHUTDOWN), device gone, short write
    std::uint64_t short_writes = 0;           // of those, writes the kernel took only part of
    std::uint64_t reports_received = 0;       // full-length reports handed to the caller
    std::uint64_t reports_malformed = 0;      // received with a length other than N (dropped)
    std::uint64_t reopens = 0;                // times the node or device was opened again
};

class HidEndpoint {
public:
    virtual ~HidEndpoint() = default;
    HidEndpoint() = default;
    HidEndpoint(const HidEndpoint&) = delete;
    HidEndpoint& operator=(const HidEndpoint&) = delete;

    // The URL it was opened with (for messages).
    virtual const std::string& url() const noexcept = 0;
    virtual HidSide side() const noexcept = 0;
    // N, fixed for the endpoint's life.
    virtual ReportSize report_size() const noexcept = 0;
    std::size_t report_bytes() const noexcept { return emask::protocol::hid::report_bytes(report_size()); }

    // Sends one report: exactly N bytes, byte 0 the id of a report this side
    // sends. Waits at most timeout_ms for the link to take it. Errors:
    // kInvalidArgument (wrong length or id; nothing sent, not counted);
    // kTimeout (the previous report has not been collected: the peer is not
    // reading); kDisconnected (no host / device gone; the endpoint reopens the
    // node later by itself); kIo (a short write, or another OS error). Every
    // error but kInvalidArgument counts in reports_not_delivered.
    virtual Status send(std::span<const std::uint8_t> report, std::int32_t timeout_ms) = 0;

    // Receives one report into `buffer` (at least N bytes; a larger buffer
    // lets the length check see over-long reports), waiting at most
    // timeout_ms. Returns N. Errors: kInvalidArgument (buffer shorter than N);
    // kTimeout (nothing arrived); kProtocol (a report of another length: it is
    // dropped and counted in reports_malformed); kDisconnected; kIo.
    virtual Expected<std::size_t> receive(std::span<std::uint8_t> buffer, std::int32_t timeout_ms) = 0;

    // A descriptor for the caller's poll loop (POLLIN: receive() has a report;
    // POLLOUT: send() will not wait), or -1 when there is none: the link is
    // down, or the backend hides it (hidapi), so use receive(timeout) instead.
    // It changes when the endpoint reopens the node; ask again after errors.
    virtual int fd() const noexcept = 0;

    virtual HidLinkState state() const noexcept = 0;

    // Closes and opens the node or device again now, regardless of the reopen
    // interval (e.g. after `udevadm settle` following a rebind). Errors: as
    // the backend's open function.
    virtual Status reopen() = 0;

    virtual HidEndpointStats stats() const noexcept = 0;
};

// Checks a report before it is sent from `side`: exactly report_bytes(size)
// bytes, and byte 0 is the id of a report of the direction that side sends.
// Errors: kInvalidArgument naming the length or the id, e.g. "report is 63
// bytes, expected exactly 64 (N includes the Report ID byte)".
Status validate_outgoing_report(std::span<const std::uint8_t> report, ReportSize size, HidSide side);

// Checks the length of a received report. Errors: kProtocol, e.g. "received a
// 64-byte report, expected 1024 (do both sides use the same report size?)".
Status check_received_length(std::size_t length, ReportSize size);

// Checks that a receive buffer holds a whole report. Errors:
// kInvalidArgument, e.g. "hidsock:/x: receive buffer of 63 bytes, need 64".
Status check_receive_buffer(std::size_t buffer_bytes, ReportSize size, std::string_view url);

// Opens the device-side backend named by `url` (hidg:..., hidsock:...);
// `config_key` names where the URL came from (e.g. "usb.hid") for messages.
// Errors: kInvalidArgument (malformed URL, unknown or host-side scheme), and
// the backend's (hidg_endpoint.hpp; hidsock: kNotFound when no simulator
// listens at the path, kProtocol when it refuses the device role).
Expected<std::unique_ptr<HidEndpoint>> open_hid_device_endpoint(std::string_view url,
                                                                std::string_view config_key);

// Opens the host-side backend named by `url` (hidapi:..., hidsock:...).
// Errors: kInvalidArgument (malformed URL, unknown or device-side scheme), and
// the backend's (hidapi_endpoint.hpp; hidsock: kNotFound when no simulator
// listens or no appliance is on the link, kProtocol for another report size).
Expected<std::unique_ptr<HidEndpoint>> open_hid_host_endpoint(std::string_view url,
                                                              std::string_view config_key);

}  // namespace emask::drivers
