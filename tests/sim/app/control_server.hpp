// The control socket: a Unix SOCK_STREAM socket that takes one text command
// per line and answers with zero or more lines, then "ok" or "error: WHY".
// Plain text, so `emask-sim ctl`, a test, or `socat - UNIX:PATH` can drive it.
//
//   fault NAME [ARGS]   apply a named fault (faults.hpp catalogue)
//   faults              every fault's current value
//   status              the world: turntable angle and speed, lights, lines
//   quit                stop the simulator
#pragma once

#include <atomic>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "emask/drivers/status.hpp"
#include "emask/drivers/unique_fd.hpp"
#include "emask/sim/world.hpp"

namespace emask::sim::app {

// Runs one command against the world; appends reply lines (without the
// final ok/error line). Errors: the command's own, e.g. an unknown fault.
drivers::Status run_control_command(World& world, const std::string& line, std::vector<std::string>& reply,
                                    bool& quit_requested);

class ControlServer {
public:
    // Listens at `path` (replacing a stale socket). Errors: kBusy (another
    // simulator answers there), kInvalidArgument (path too long), kIo.
    static drivers::Expected<std::unique_ptr<ControlServer>> start(World& world, const std::string& path,
                                                                   std::function<void()> on_quit);
    ~ControlServer();
    ControlServer(const ControlServer&) = delete;
    ControlServer& operator=(const ControlServer&) = delete;

private:
    ControlServer(World& world, std::string path, drivers::UniqueFd listener, std::function<void()> on_quit);
    void run();

    World& world_;
    std::string path_;
    drivers::UniqueFd listener_;
    drivers::UniqueFd wake_;  // eventfd: tells run() to stop
    std::function<void()> on_quit_;
    std::thread thread_;
};

// The client side: sends `line` to the simulator at `path`, waits at most
// timeout_ms for the answer, and returns the reply lines. Errors: kNotFound
// (no simulator at path), kTimeout, kProtocol (the simulator answered
// "error: ..." — the message is its reason), kIo.
drivers::Expected<std::vector<std::string>> send_control_command(const std::string& path,
                                                                 const std::string& line,
                                                                 int timeout_ms = 5000);

}  // namespace emask::sim::app
