#include "device/discovery.hpp"

#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>

#include "emask/drivers/hid_url.hpp"
#include "emask/drivers/hidapi_endpoint.hpp"
#include "emask/protocol/hid/report.hpp"

namespace emask::host::device {
namespace {

using drivers::Status;
using drivers::StatusCode;

std::string usb_ids() {
    return drivers::format_usb_id(protocol::hid::kUsbVendorId, protocol::hid::kUsbProductId);
}

// True when `path` is a socket that accepts a connection. Only connect()s and
// closes at once, without the Hello handshake: the virtual link takes one host
// end, and a probe must not take (or be refused) that role while a real
// client holds it.
bool sim_socket_accepts(const std::string& path) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0 || !S_ISSOCK(st.st_mode)) return false;
    sockaddr_un addr{};
    if (path.size() >= sizeof addr.sun_path) return false;
    addr.sun_family = AF_UNIX;
    std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
    const int fd = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
    if (fd < 0) return false;
    const bool ok = ::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0;
    ::close(fd);
    return ok;
}

std::string join(const std::vector<std::string>& items, const char* separator) {
    std::string out;
    for (const std::string& item : items) out += (out.empty() ? "" : separator) + item;
    return out;
}

}  // namespace

DiscoveryOptions default_discovery() {
    DiscoveryOptions options;
    const char* dir = std::getenv("EMASK_SIM_DIR");
    const std::string base = dir != nullptr && *dir != '\0' ? dir : "/tmp/emask-sim";
    options.sim_sockets.push_back(base + "/hid.sock");
    return options;
}

drivers::Expected<std::vector<DeviceEntry>> list_devices(const DiscoveryOptions& options) {
    std::vector<DeviceEntry> out;
    if (options.include_usb) {
        auto found =
            drivers::enumerate_hid_devices(protocol::hid::kUsbVendorId, protocol::hid::kUsbProductId);
        if (!found)
            return Status(found.status().code(), "USB " + usb_ids() + ": " + found.status().message());
        for (const drivers::HidDeviceInfo& hid : *found) {
            DeviceEntry e;
            // A serial with ':' cannot be written in the URL: such a device
            // is opened as the first one with our ids.
            const bool url_serial = !hid.serial.empty() && hid.serial.find(':') == std::string::npos;
            e.url = "hidapi:" + usb_ids() + (url_serial ? ":" + hid.serial : "");
            e.transport = "usb";
            e.serial = hid.serial;
            e.product = hid.product;
            e.path = hid.path;
            out.push_back(std::move(e));
        }
    }
    for (const std::string& socket : options.sim_sockets) {
        if (!sim_socket_accepts(socket)) continue;
        DeviceEntry e;
        e.url = "hidsock:" + socket;
        e.transport = "sim";
        e.product = "emask-sim";
        e.path = socket;
        out.push_back(std::move(e));
    }
    return out;
}

drivers::Expected<std::string> resolve_device(const DeviceSelector& selector,
                                              const DiscoveryOptions& options) {
    if (!selector.url.empty()) return selector.url;
    if (selector.serial.empty()) {
        const char* env = std::getenv("EMASK_DEVICE");
        if (env != nullptr && *env != '\0') return std::string(env);
    }
    auto found = list_devices(options);
    if (!found) return found.status();
    if (!selector.serial.empty()) {
        std::vector<std::string> serials;
        for (const DeviceEntry& e : *found) {
            if (e.transport != "usb") continue;
            if (e.serial == selector.serial) return e.url;
            serials.push_back(e.serial.empty() ? "(none)" : e.serial);
        }
        return Status(
            StatusCode::kNotFound,
            "no appliance with serial " + selector.serial + " (USB " + usb_ids() +
                " serials present: " + (serials.empty() ? std::string("none") : join(serials, ", ")) + ")");
    }
    if (found->empty()) {
        std::string looked = "USB " + usb_ids();
        if (!options.include_usb) looked = "no USB";
        for (const std::string& s : options.sim_sockets) looked += " and " + s;
        return Status(StatusCode::kNotFound, "no appliance found (looked for " + looked +
                                                 "; is it plugged in? is emask-sim running?)");
    }
    if (found->size() > 1) {
        std::vector<std::string> urls;
        for (const DeviceEntry& e : *found) urls.push_back(e.url);
        return Status(StatusCode::kInvalidArgument, std::to_string(found->size()) + " appliances found (" +
                                                        join(urls, ", ") +
                                                        "): choose one with --device or --serial");
    }
    return found->front().url;
}

}  // namespace emask::host::device
