#include "cli/device_options.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <iostream>

#include "device/discovery.hpp"

namespace emask::host::cli {

namespace {

namespace ph = protocol::hid;
using drivers::StatusCode;

// The appliance's messages mostly name the URL already; when they do not, the
// user still has to know which device the line is about.
std::string naming(const std::string& url, const std::string& message) {
    if (message.find(url) != std::string::npos) return message;
    return url + ": " + message;
}

}  // namespace

void add_device_options(CLI::App& command, DeviceOptions& options) {
    command.add_option("--device", options.device,
                       "Appliance URL: hidapi:VID:PID[:SERIAL] or hidsock:PATH (default: $EMASK_DEVICE, "
                       "else the only appliance found)");
    command.add_option("--serial", options.serial, "Choose the USB appliance with this serial number");
    command.add_option("--connect-timeout-ms", options.connect_timeout_ms,
                       "How long to wait for the appliance to open (default 3000)");
}

device::DeviceClient connect_device(const DeviceOptions& options) {
    const auto timeout_ms = parse_unsigned("--connect-timeout-ms", options.connect_timeout_ms, 1, 3'600'000);
    if (!options.device.empty() && !options.serial.empty())
        throw CommandFailure(kExitUsage, "give --device or --serial, not both");
    auto url = device::resolve_device({options.device, options.serial}, device::default_discovery());
    if (!url) {
        const int code = url.status().code() == StatusCode::kInvalidArgument ? kExitUsage : kExitDevice;
        throw CommandFailure(code, url.status().message());
    }
    auto client = device::DeviceClient::connect(*url, std::chrono::milliseconds(timeout_ms));
    if (!client) {
        const int code = client.status().code() == StatusCode::kInvalidArgument ? kExitUsage : kExitDevice;
        throw CommandFailure(code, naming(*url, client.status().message()));
    }
    return std::move(*client);
}

int exit_code_for(const drivers::Status& status) {
    switch (status.code()) {
        case StatusCode::kUnsupported:
        case StatusCode::kInvalidArgument:
        case StatusCode::kBusy:
        case StatusCode::kNotFound:
        case StatusCode::kBadState: return kExitRefused;
        default: return kExitDevice;
    }
}

ph::Reply command_or_throw(device::DeviceClient& client, const ph::CommandArgs& args,
                           const device::CommandPolicy& policy) {
    auto reply = client.command(args, policy);
    if (!reply) throw CommandFailure(kExitDevice, reply.status().message());
    const drivers::Status checked = device::check_reply(*reply, client.last_status());
    if (!checked) throw CommandFailure(kExitRefused, checked.message());
    return *reply;
}

std::uint64_t parse_unsigned(const std::string& flag, const std::string& text, std::uint64_t min,
                             std::uint64_t max) {
    const std::string expected =
        flag + ": expected an integer from " + std::to_string(min) + " to " + std::to_string(max);
    if (text.empty() || text.front() == '-' || text.front() == '+' || text.front() == ' ')
        throw CommandFailure(kExitUsage, expected + ", got '" + text + "'");
    errno = 0;
    char* end = nullptr;
    const unsigned long long value = std::strtoull(text.c_str(), &end, 0);
    if (errno != 0 || end == text.c_str() || *end != '\0' || value < min || value > max)
        throw CommandFailure(kExitUsage, expected + ", got '" + text + "'");
    return value;
}

double parse_positive(const std::string& flag, const std::string& text, double max) {
    const std::string expected =
        flag + ": expected a number > 0 and <= " + std::to_string(static_cast<int>(max));
    errno = 0;
    char* end = nullptr;
    const double value = text.empty() ? 0.0 : std::strtod(text.c_str(), &end);
    if (text.empty() || errno != 0 || end == text.c_str() || *end != '\0' || !std::isfinite(value) ||
        value <= 0.0 || value > max)
        throw CommandFailure(kExitUsage, expected + ", got '" + text + "'");
    return value;
}

void reject_extras(const CLI::App& command) {
    const std::vector<std::string> extras = command.remaining();
    if (extras.empty()) return;
    const std::string& first = extras.front();
    if (!first.empty() && first.front() == '-')
        throw CommandFailure(kExitUsage, "unknown option '" + first + "' (see --help)");
    throw CommandFailure(kExitUsage, "unexpected argument '" + first + "' (see --help)");
}

int run_device_command(const std::string& name, const std::function<int()>& body) {
    try {
        return body();
    } catch (const CommandFailure& failure) {
        std::cerr << "emask " << name << ": " << failure.what() << "\n";
        return failure.code();
    } catch (const std::exception& e) {
        std::cerr << "emask " << name << ": " << e.what() << "\n";
        return kExitDevice;
    }
}

void run_as_callback(const std::string& name, const std::function<int()>& body) {
    const int code = run_device_command(name, body);
    if (code != kExitOk) throw CLI::RuntimeError(code);
}

}  // namespace emask::host::cli
