// One simulated appliance for a whole-daemon test: a private emask-sim
// (SimProcess), the real emaskd against it (DaemonProcess, with
// EMASK_SIM_DIR = the simulator's folder and boards/sim/board.toml), and the
// host end of its HID link (DeviceClient).
//
//   auto app = Appliance::start({}).value();   // Idle, client connected
//   app->client->command(ph::GetInfo{}, within(1s));
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "daemon_process.hpp"
#include "device_client.hpp"
#include "emask/drivers/status.hpp"
#include "sim_process.hpp"

namespace emask::firmware::daemon::testing {

struct ApplianceOptions {
    // The board both processes read; empty: boards/sim/board.toml. Another
    // board (boards/sim-kernel) may have real kernel devices in it.
    std::string board;
    // The host end's URL; empty: the simulator's hidsock link. On the
    // kernel-in-the-loop board: hidapi:1209:e4a5[:SERIAL].
    std::string host_url;
    std::vector<std::string> sim_args;                   // e.g. {"--fault", "camera.drop=5"}
    std::vector<std::string> daemon_args;                // more emaskd arguments
    std::chrono::milliseconds sim_ready_timeout{20000};  // the simulator's endpoints up
    std::chrono::milliseconds connect_timeout{20000};
    std::chrono::milliseconds idle_timeout{20000};  // 0: do not wait for Idle
};

class Appliance {
public:
    // Starts the simulator, the daemon and the client; waits for Idle.
    // Errors name the piece that failed and carry the daemon's last output.
    static drivers::Expected<std::unique_ptr<Appliance>> start(const ApplianceOptions& options);

    ~Appliance();  // client, daemon, simulator: in that order

    sim::testing::SimProcess sim;
    std::optional<DaemonProcess> daemon;
    std::optional<DeviceClient> client;

    // The options the daemon was (and is again by restart_daemon) started with.
    DaemonProcess::Options daemon_options() const;
    // Starts emaskd again (after kill9 or stop) and waits for Idle; the
    // client reconnects by itself. Errors as start().
    drivers::Status restart_daemon(std::chrono::milliseconds idle_timeout = std::chrono::milliseconds(20000));
    // The URL the client connects to (options.host_url or the hidsock link).
    std::string host_url() const;
    // The truth folder of the simulator.
    std::string truth_dir() const { return sim.endpoint("truth_dir"); }
    // Sends a sim control command; the error names the command.
    drivers::Status ctl(const std::string& command) const;
    // The last `max_chars` of the daemon's and the simulator's output, for
    // failure messages.
    std::string diagnostics(std::size_t max_chars = 4000);

private:
    explicit Appliance(sim::testing::SimProcess&& s) : sim(std::move(s)) {}
    ApplianceOptions options_;
};

// The daemon state name and fault bit names, for messages: "fault
// [drive_heartbeat,light_timeout]".
std::string describe(const protocol::hid::Status& status);

}  // namespace emask::firmware::daemon::testing
