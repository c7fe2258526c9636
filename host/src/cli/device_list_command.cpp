// `emask devices [--json]`: every appliance this computer can talk to, real
// (USB 1209:e4a5 through hidapi) or simulated (emask-sim's hidsock socket).
#include <iostream>
#include <memory>

#include "cli/device_commands.hpp"
#include "cli/device_json.hpp"
#include "cli/device_options.hpp"
#include "device/discovery.hpp"

namespace emask::host::cli {

namespace {

struct DevicesOptions {
    bool json = false;
};

int run_devices(const CLI::App& cmd, const DevicesOptions& o) {
    reject_extras(cmd);
    const device::DiscoveryOptions discovery = device::default_discovery();
    auto found = device::list_devices(discovery);
    if (!found) throw CommandFailure(kExitDevice, found.status().message());
    if (o.json) {
        nlohmann::json list = nlohmann::json::array();
        for (const device::DeviceEntry& e : *found) list.push_back(device_entry_json(e));
        std::cout << list.dump(2) << "\n";
    }
    if (found->empty()) {
        std::string sockets;
        for (const std::string& s : discovery.sim_sockets) sockets += (sockets.empty() ? "" : ", ") + s;
        std::cerr << "emask devices: no appliance found (looked for USB 1209:e4a5"
                  << (sockets.empty() ? std::string() : " and " + sockets)
                  << "; is it plugged in? is emask-sim running?)\n";
        return kExitOk;
    }
    if (o.json) return kExitOk;
    for (const device::DeviceEntry& e : *found)
        std::cout << e.url << "  " << e.transport << "  serial=" << (e.serial.empty() ? "-" : e.serial)
                  << "  product=" << (e.product.empty() ? "-" : e.product) << "  path=" << e.path << "\n";
    return kExitOk;
}

}  // namespace

void add_devices_command(CLI::App& app) {
    auto opts = std::make_shared<DevicesOptions>();
    CLI::App* cmd = app.add_subcommand("devices", "List the appliances found (USB and simulated)");
    cmd->allow_extras();
    cmd->add_flag("--json", opts->json, "Print a JSON array");
    cmd->callback([cmd, opts] { run_as_callback("devices", [&] { return run_devices(*cmd, *opts); }); });
}

}  // namespace emask::host::cli
