// `emask devices|status|scan|sessions|stop|clear-fault`: the appliance over
// USB-HID (docs/host-cli.md).
#include "cli/device_commands.hpp"

#include "cli/commands.hpp"

namespace emask::host {

void add_device_commands(CLI::App& app) {
    cli::add_devices_command(app);
    cli::add_status_command(app);
    cli::add_scan_command(app);
    cli::add_sessions_command(app);
    cli::add_stop_commands(app);
}

}  // namespace emask::host
