// One scenario's simulated appliance, driven through the real `emask` CLI:
// emask-sim + emaskd (the whole-daemon harness's Appliance), with the
// harness's own HID client closed again once the daemon is Idle, because the
// virtual link takes one host end only (docs/sim/hid.md §3.1) and that end
// belongs to the CLI under test. Every CLI run gets EMASK_DEVICE (the
// appliance's hidsock URL) and EMASK_SIM_DIR (its world) in its environment.
//
//   auto s = Scenario::start().value();
//   CliResult r = s->cli({"status", "--json"}, 10s);
//   auto st = s->wait_status_json([](const nlohmann::json& j) { return j["state"] == "idle"; }, 5s);
#pragma once

#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "appliance.hpp"
#include "cli_process.hpp"
#include "device/device_client.hpp"
#include "emask/drivers/status.hpp"

namespace emask::e2e {

using firmware::daemon::testing::Appliance;
using firmware::daemon::testing::ApplianceOptions;

class Scenario {
public:
    // Starts the appliance, waits for Idle, then closes the harness's client.
    // Errors: Appliance::start's (naming the piece that failed).
    static drivers::Expected<std::unique_ptr<Scenario>> start(const ApplianceOptions& options = {});

    std::unique_ptr<Appliance> app;

    // The host end's URL: "hidsock:PATH" of the virtual HID link, or the
    // ApplianceOptions host_url (hidapi:... on the kernel board).
    std::string device_url() const;
    // The environment every CLI run gets (EMASK_DEVICE, EMASK_SIM_DIR).
    std::map<std::string, std::string> cli_env() const;

    // Runs `emask ARGS...` to the end (killed after `timeout`).
    CliResult cli(const std::vector<std::string>& args, std::chrono::milliseconds timeout) const;
    // Starts `emask ARGS...` and returns at once.
    drivers::Expected<CliProcess> spawn(const std::vector<std::string>& args) const;

    // `emask status --json`, parsed. Errors: kIo (exit code other than 0,
    // with the CLI's stderr), kProtocol (stdout is not one JSON object).
    drivers::Expected<nlohmann::json> status_json() const;
    // Polls status_json() every `poll` until `pred` holds. Errors: kTimeout
    // naming the last status seen (or the last CLI error).
    drivers::Expected<nlohmann::json> wait_status_json(
        const std::function<bool(const nlohmann::json&)>& pred, std::chrono::milliseconds timeout,
        std::chrono::milliseconds poll = std::chrono::milliseconds(250)) const;

    // A production host client on the link (for raw reports and for
    // comparing pulled files with the device's blobs). Close it (let it go
    // out of scope) before the next CLI run.
    drivers::Expected<host::device::DeviceClient> host_client(
        std::chrono::milliseconds timeout = std::chrono::milliseconds(5000)) const;

    // Restarts emaskd after kill9 and waits for Idle (through the harness's
    // client, which is closed again afterwards).
    drivers::Status restart_daemon();

    // The daemon's and the simulator's last output, for failure messages.
    std::string diagnostics() const;

private:
    Scenario() = default;
};

// A fresh temporary folder, removed with the object.
class TempDir {
public:
    explicit TempDir(const std::string& prefix = "emask-e2e");
    ~TempDir();
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    const std::string& path() const noexcept { return path_; }
    std::string operator/(const std::string& name) const { return path_ + "/" + name; }

private:
    std::string path_;
};

// Reads a whole file ("" when it cannot be read).
std::string read_text(const std::string& path);
// True if `text` contains `word`, ignoring case.
bool mentions(const std::string& text, const std::string& word);

// Prints a measured figure to stdout and records it as a gtest property.
void report_figure(const std::string& name, double value, const char* unit);

}  // namespace emask::e2e
