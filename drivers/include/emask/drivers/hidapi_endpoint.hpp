// Host side of the HID link: hidapi 0.13.1, hidraw backend (hidapi-hidraw).
//
// What it relies on and guards against (docs/drivers.md, "HID endpoint"):
//   - hid_init() once per process, held by a reference-counted session that
//     every enumeration and endpoint shares; hid_exit() when the last goes.
//   - hid_write(): data[0] = Report ID, the length (N) includes it;
//     hid_read_timeout() returns the Report ID in data[0] and N bytes, or 0
//     on timeout (kTimeout), or -1 (hid_error() says why).
//   - Unplug: -1 with "... (device disconnected)" or an ENODEV/EIO text. The
//     handle is dead: it is closed (state kDown), and a later call enumerates
//     again (the hidrawN number can change) and reopens the same serial.
//   - 0.13.1 writes into freed memory when hid_open_path() is given anything
//     but a hidraw node (libusb/hidapi #542), so only /dev/hidrawN paths from
//     the enumeration are ever opened.
//   - N is read from the device: its report descriptor (sysfs
//     /sys/class/hidraw/hidrawN/device/report_descriptor) must equal the
//     protocol's for 64 or for 1024 bytes; anything else is not our protocol.
//   - send() cannot honour its timeout: hidraw writes block until the kernel
//     has sent the report (usbhid gives up after its own 5 s).
//   - fd() is -1: hidapi 0.13.1 does not expose its descriptor.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "emask/drivers/hid_endpoint.hpp"
#include "emask/drivers/hid_url.hpp"

namespace emask::drivers {

// One enumerated HID interface (hidapi gives one per top-level collection).
struct HidDeviceInfo {
    std::string path;  // /dev/hidrawN
    std::uint16_t vendor_id = 0;
    std::uint16_t product_id = 0;
    std::uint16_t release_bcd = 0;  // bcdDevice
    std::string serial;             // UTF-8; empty when the device has none
    std::string manufacturer;       // UTF-8
    std::string product;            // UTF-8
    int interface_number = -1;      // -1 when unknown
    std::uint16_t usage_page = 0;
    std::uint16_t usage = 0;
};

// The hidraw interfaces whose USB ids are vendor_id:product_id (an empty list
// when none are plugged in). Errors: kInvalidArgument for a 0 id (hidapi
// would take it as "any"); kIo when hidapi cannot initialise or enumerate
// (its hid_error text in the message).
Expected<std::vector<HidDeviceInfo>> enumerate_hid_devices(std::uint16_t vendor_id, std::uint16_t product_id);

struct HidApiOptions {
    // How often, at most, an unplugged device is looked for again (an
    // enumeration each time); 0 looks on every failing call.
    std::int32_t reopen_interval_ms = 500;
};

// Opens the device with the URL's ids: the one whose serial equals
// url.serial, or the first one when url.serial is empty. Errors: kNotFound
// ("no HID device 1209:e4a5 found (is the appliance plugged in? udev rule
// installed?)", or naming the serial and the serials present); kPermission
// (names the udev rule); kProtocol when the report descriptor is not the
// emask one; kIo (hid_error text, or the sysfs file that could not be read).
Expected<std::unique_ptr<HidEndpoint>> open_hidapi_endpoint(const HidApiUrl& url, std::string_view config_key,
                                                            const HidApiOptions& options = {});

// True for "/dev/hidraw" followed by one or more digits and nothing else:
// the only paths given to hid_open_path() (see the 0.13.1 bug above).
bool is_hidraw_path(std::string_view path) noexcept;

// The sysfs file holding the report descriptor of a hidraw node:
// "/dev/hidraw3" -> "/sys/class/hidraw/hidraw3/device/report_descriptor".
// Precondition: is_hidraw_path(path).
std::string hidraw_descriptor_sysfs_path(std::string_view path);

// The report size whose protocol descriptor equals `descriptor` byte for
// byte, or nullopt (another device, or another protocol version).
std::optional<ReportSize> report_size_for_descriptor(std::span<const std::uint8_t> descriptor) noexcept;

// True when a hid_error() text after a failed read or write means the device
// is gone: hid_read_timeout's "(device disconnected)", or the strerror() text
// of ENODEV, EIO, ESHUTDOWN or EPIPE.
bool hidapi_error_means_unplugged(std::string_view text);

// hidapi's wide strings (UTF-32 on Linux) as UTF-8; nullptr gives "". Code
// points that are not Unicode scalar values become U+FFFD.
std::string wide_to_utf8(const wchar_t* text);

}  // namespace emask::drivers
