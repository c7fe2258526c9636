// `emask stop` and `emask clear-fault`: end what the appliance is doing, and
// clear its latched faults once their causes are gone.
#include <chrono>
#include <iostream>
#include <memory>
#include <sstream>

#include "cli/device_commands.hpp"
#include "cli/device_json.hpp"
#include "cli/device_options.hpp"

namespace emask::host::cli {

namespace {

namespace ph = protocol::hid;

struct StopOptions {
    DeviceOptions device;
    std::string timeout_s = "30";
};

struct ClearFaultOptions {
    DeviceOptions device;
    std::string mask;
    bool all = false;
};

bool at_rest(const ph::Status& s) {
    return s.state == ph::DaemonState::kIdle || s.state == ph::DaemonState::kFault ||
           s.state == ph::DaemonState::kEstop;
}

int run_stop(const CLI::App& cmd, const StopOptions& o) {
    reject_extras(cmd);
    const double timeout_s = parse_positive("--timeout-s", o.timeout_s, 3600.0);
    device::DeviceClient client = connect_device(o.device);
    command_or_throw(client, ph::Stop{});
    auto reached =
        client.wait_status(at_rest, std::chrono::milliseconds(static_cast<std::int64_t>(timeout_s * 1000.0)));
    if (!reached) throw CommandFailure(kExitDevice, "after stop: " + reached.status().message());
    std::cout << "stopped: the appliance is " << ph::to_string(reached->state);
    if (reached->fault_bits != 0)
        std::cout << " (faults: " << device::fault_names(reached->fault_bits) << ")";
    std::cout << "\n";
    return kExitOk;
}

// "estop,drive_heartbeat", "0x5" or "5".
std::uint32_t parse_fault_mask(const std::string& text) {
    if (!text.empty() && text.front() >= '0' && text.front() <= '9') {
        const auto mask = static_cast<std::uint32_t>(parse_unsigned("--mask", text, 1, ph::fault::kAll));
        if ((mask & ~ph::fault::kAll) != 0)
            throw CommandFailure(kExitUsage, "--mask: reserved fault bits set in '" + text + "'");
        return mask;
    }
    std::uint32_t mask = 0;
    std::stringstream names(text);
    std::string name;
    while (std::getline(names, name, ',')) {
        bool known = false;
        for (unsigned bit = 0; bit < 32; ++bit) {
            const char* bit_name = ph::fault_bit_name(bit);
            if (bit_name != nullptr && name == bit_name) {
                mask |= 1U << bit;
                known = true;
            }
        }
        if (!known)
            throw CommandFailure(kExitUsage, "--mask: unknown fault '" + name +
                                                 "' (expected bits such as 0x5, or names such as "
                                                 "estop,drive_heartbeat)");
    }
    if (mask == 0)
        throw CommandFailure(kExitUsage, "--mask: expected fault bits or names, got '" + text + "'");
    return mask;
}

int run_clear_fault(const CLI::App& cmd, const ClearFaultOptions& o) {
    reject_extras(cmd);
    if (o.all && !o.mask.empty()) throw CommandFailure(kExitUsage, "give --mask or --all, not both");
    const std::uint32_t mask = o.mask.empty() ? ph::fault::kAll : parse_fault_mask(o.mask);
    device::DeviceClient client = connect_device(o.device);
    // A Status first, so that a refusal can name the faults that stay latched.
    (void)client.status();
    // With a drive fault latched the daemon answers only once it has tried to
    // bring the drive back, up to 6 s later (firmware/src/daemon/core/
    // daemon_commands.cpp, PendingClear): wait longer than that.
    device::CommandPolicy slow;
    slow.timeout = std::chrono::milliseconds(8000);
    slow.retries = 1;
    command_or_throw(client, ph::ClearFault{mask}, slow);
    auto now = client.status();
    if (!now) throw CommandFailure(exit_code_for(now.status()), "get-status: " + now.status().message());
    if (now->fault_bits == 0)
        std::cout << "no fault latched; the appliance is " << ph::to_string(now->state) << "\n";
    else
        std::cout << "still latched: " << device::fault_names(now->fault_bits) << "; the appliance is "
                  << ph::to_string(now->state) << "\n";
    return kExitOk;
}

}  // namespace

void add_stop_commands(CLI::App& app) {
    auto stop = std::make_shared<StopOptions>();
    CLI::App* stop_cmd =
        app.add_subcommand("stop", "Stop scanning/tracking and wait until the appliance rests");
    stop_cmd->allow_extras();
    add_device_options(*stop_cmd, stop->device);
    stop_cmd->add_option("--timeout-s", stop->timeout_s,
                         "How long to wait for idle/fault/estop (default 30)");
    stop_cmd->callback(
        [stop_cmd, stop] { run_as_callback("stop", [&] { return run_stop(*stop_cmd, *stop); }); });

    auto clear = std::make_shared<ClearFaultOptions>();
    CLI::App* clear_cmd = app.add_subcommand("clear-fault", "Clear latched faults (whose cause is gone)");
    clear_cmd->allow_extras();
    add_device_options(*clear_cmd, clear->device);
    clear_cmd->add_option("--mask", clear->mask, "Fault bits (0x5) or names (estop,drive_heartbeat)");
    clear_cmd->add_flag("--all", clear->all, "Every fault (the default)");
    clear_cmd->callback([clear_cmd, clear] {
        run_as_callback("clear-fault", [&] { return run_clear_fault(*clear_cmd, *clear); });
    });
}

}  // namespace emask::host::cli
