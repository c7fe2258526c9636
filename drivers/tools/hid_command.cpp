// emask-hw hid list: which emask appliances this computer sees over USB-HID,
// through the same hidapi enumeration the host endpoint uses.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "emask/drivers/hid_url.hpp"
#include "emask/drivers/hidapi_endpoint.hpp"
#include "emask/protocol/hid/report.hpp"

namespace emask::hw {
namespace {

using namespace emask::drivers;
namespace hid = emask::protocol::hid;

[[noreturn]] void fail(const std::string& message) {
    std::cerr << "hid: " << message << "\n";
    throw CLI::RuntimeError(1);
}

// "1209:e4a5" -> ids, through the same parser as the host URL.
HidApiUrl parse_ids(const std::string& ids) {
    auto url = parse_hidapi_url("hidapi:" + ids, "--id");
    if (!url) fail(url.status().message());
    return *url;
}

// The report size the device declares, for the listing.
std::string report_size_text(const std::string& path) {
    if (!is_hidraw_path(path)) return "not a hidraw node";
    std::FILE* f = std::fopen(hidraw_descriptor_sysfs_path(path).c_str(), "rb");
    if (f == nullptr) return "unknown (report descriptor unreadable)";
    unsigned char buf[4097];
    const std::size_t n = std::fread(buf, 1, sizeof buf, f);
    std::fclose(f);
    const auto size = report_size_for_descriptor(std::span<const std::uint8_t>(buf, n));
    if (!size) return "not the emask descriptor (another protocol version?)";
    return std::to_string(hid::report_bytes(*size)) + "-byte reports";
}

void run_list(const std::string& ids_text) {
    const HidApiUrl ids = parse_ids(ids_text);
    auto devices = enumerate_hid_devices(ids.vendor_id, ids.product_id);
    if (!devices) fail(devices.status().message());
    const std::string ids_shown = format_usb_id(ids.vendor_id, ids.product_id);
    if (devices->empty()) {
        fail("no emask appliance found (no HID device " + ids_shown +
             "). Check: the USB-C cable goes to the appliance's device port; on the appliance, "
             "`emask-gadget status` says up; here, boards/common/udev/70-emask.rules is installed "
             "(ls -l /dev/hidraw*)");
    }
    for (const HidDeviceInfo& d : *devices) {
        std::cout << d.path << "  " << ids_shown << "  serial \"" << d.serial << "\"  \"" << d.manufacturer
                  << "\" \"" << d.product << "\"  interface " << d.interface_number << "  "
                  << report_size_text(d.path) << "\n";
    }
    std::cout << "URL: hidapi:" << ids_shown.substr(0, 4) << ":" << ids_shown.substr(5)
              << (devices->size() > 1 ? ":SERIAL (several found: name one)" : "") << "\n";
}

}  // namespace

void add_hid_command(CLI::App& app) {
    auto* hid_cmd = app.add_subcommand("hid", "USB-HID link to the appliance (host side, hidapi)");
    hid_cmd->require_subcommand(1);
    auto* list =
        hid_cmd->add_subcommand("list", "list the emask appliances plugged in (path, serial, product)");
    auto ids = std::make_shared<std::string>(format_usb_id(hid::kUsbVendorId, hid::kUsbProductId));
    list->add_option("--id", *ids, "USB ids VID:PID in hex")->capture_default_str();
    list->callback([ids] { run_list(*ids); });
}

}  // namespace emask::hw
