// What every device command shares (docs/host-cli.md): the device selection
// options, connecting, the exit codes of the CLI specification, and the one
// line error a command ends with. Also used by `track --live` and
// `view --live`, so that every command chooses its appliance the same way.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include "device/device_client.hpp"

namespace emask::host::cli {

// The exit codes of every device command.
enum ExitCode : int {
    kExitOk = 0,
    kExitDevice = 1,      // absent device, link lost, transfer failed, timeout, local I/O
    kExitUsage = 2,       // bad arguments or bad input files (the message names the flag/file)
    kExitRefused = 3,     // the device answered with a refusal (its result code named)
    kExitIncomplete = 4,  // the session ended incomplete; its data was pulled/kept
};

// Thrown inside a command to end it: run_device_command() prints
// "emask CMD: message" on stderr and exits with `code`.
class CommandFailure : public std::runtime_error {
public:
    CommandFailure(int code, const std::string& message) : std::runtime_error(message), code_(code) {}
    int code() const noexcept { return code_; }

private:
    int code_;
};

// `--device URL`, `--serial S`, `--connect-timeout-ms MS` (kept as text so
// that a bad value is our exit 2 naming the flag, not CLI11's own code).
struct DeviceOptions {
    std::string device;
    std::string serial;
    std::string connect_timeout_ms = "3000";
};
void add_device_options(CLI::App& command, DeviceOptions& options);

// Resolves the appliance (--device, --serial, $EMASK_DEVICE, else the only
// one found) and connects. Throws CommandFailure: kExitUsage for a bad
// timeout, --device together with --serial, a malformed URL, or several
// appliances to choose from; kExitDevice when none is found or it does not
// open (the message names the URL or the path).
device::DeviceClient connect_device(const DeviceOptions& options);

// Exit code for an error of a request to the device (get-info, list, pull):
// the device's refusals (not-found, bad-state, fault-active, busy, bad
// argument) → kExitRefused, the link and local I/O → kExitDevice.
int exit_code_for(const drivers::Status& status);

// Sends `args` and requires an ok/limited Reply. Throws CommandFailure:
// kExitDevice when no Reply came (link, timeout), kExitRefused naming the
// result code (check_reply's message) otherwise.
protocol::hid::Reply command_or_throw(device::DeviceClient& client, const protocol::hid::CommandArgs& args,
                                      const device::CommandPolicy& policy = {});

// Parses an unsigned integer option in [min, max] (decimal, or hex with 0x).
// Throws CommandFailure(kExitUsage) naming the flag and the range.
std::uint64_t parse_unsigned(const std::string& flag, const std::string& text, std::uint64_t min,
                             std::uint64_t max);
// Parses a finite number > 0 and <= max. Throws as parse_unsigned.
double parse_positive(const std::string& flag, const std::string& text, double max);

// Refuses what CLI11 left over (unknown options, extra arguments) with
// kExitUsage naming the first of them. Commands allow extras for this, so a
// typo is exit 2 like every other usage error.
void reject_extras(const CLI::App& command);

// Runs `body` as the command `name`: a CommandFailure becomes one line
// "emask NAME: message" on stderr and its exit code; any other exception
// exit 1. Returns the exit code (0 when body returns normally).
int run_device_command(const std::string& name, const std::function<int()>& body);

// As run_device_command, for a CLI11 callback: throws CLI::RuntimeError(code)
// when the code is not 0.
void run_as_callback(const std::string& name, const std::function<int()>& body);

}  // namespace emask::host::cli
