// `emask protocol ...`: inspect the wire contract compiled into this binary.
#include "cli/commands.hpp"

namespace emask::host {

void add_protocol_command(CLI::App& app) {
    auto* cmd = app.add_subcommand("protocol", "Inspect the device/host wire protocol");
    cmd->require_subcommand(1);
}

}  // namespace emask::host
