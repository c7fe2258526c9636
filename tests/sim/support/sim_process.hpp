// For hardware-in-the-loop tests: runs one emask-sim process in a private
// folder, waits until its endpoints are up, and stops it again.
//
//   SimProcess sim = SimProcess::start({"--fault", "can.drop=5"}).value();
//   open_can_bus("simcan:" + sim.endpoint("can"), "test");
//   sim.ctl("fault drive.fault 0x7500");
//
// The simulator gets EMASK_SIM_DIR = the private folder, Modbus TCP on a
// free port, and its endpoints JSON there; the folder is removed at the end.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <map>
#include <string>
#include <vector>

#include "emask/drivers/status.hpp"

namespace emask::sim::testing {

class SimProcess {
public:
    struct Options {
        std::string binary = EMASK_SIM_BINARY;     // the emask-sim under test
        std::string board = EMASK_SIM_BOARD_FILE;  // boards/sim/board.toml
        std::vector<std::string> args;             // more flags
        std::chrono::milliseconds ready_timeout{20000};
    };

    // Starts the simulator and waits for its endpoints JSON. Errors: kIo
    // (spawn failed), kTimeout (not ready in time: the message holds its
    // stderr), kProtocol (it exited early: its exit code and stderr).
    static drivers::Expected<SimProcess> start(const Options& options);
    static drivers::Expected<SimProcess> start(std::vector<std::string> args = {});

    SimProcess(SimProcess&& other) noexcept;
    SimProcess& operator=(SimProcess&&) = delete;
    SimProcess(const SimProcess&) = delete;
    ~SimProcess();  // stop()

    // A value from the endpoints JSON ("can", "gpio", "camera", "hid", "ctl",
    // "modbus_tcp", "modbus_rtu_link", ...); empty when absent.
    std::string endpoint(const std::string& key) const;
    const std::string& dir() const noexcept { return dir_; }
    pid_t pid() const noexcept { return pid_; }

    // Sends a control command; returns the reply lines. Errors as
    // send_control_command (kProtocol carries the simulator's reason).
    drivers::Expected<std::vector<std::string>> ctl(const std::string& command) const;

    // SIGTERM, then waits up to 5 s (SIGKILL after that). Returns the exit
    // code (128 + signal when killed). Idempotent.
    int stop();
    // Everything the simulator wrote to stdout and stderr so far.
    std::string output() const;

private:
    SimProcess() = default;
    pid_t pid_ = -1;
    std::string dir_;
    std::map<std::string, std::string> endpoints_;
    int exit_code_ = -1;
};

}  // namespace emask::sim::testing
