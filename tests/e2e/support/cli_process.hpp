// Runs the real `emask` CLI binary as a child process, the way a user's
// shell would: arguments, extra environment, stdout and stderr each to their
// own file (so a test can read progress while the command runs), SIGINT for
// Ctrl-C, and a bounded wait that kills a command that hangs.
//
//   auto scan = CliProcess::start({"scan", "--out", dir}, {{"EMASK_DEVICE", url}}).value();
//   ... inject a fault ...
//   CliResult r = scan.wait(30s);   // r.exit_code, r.err, r.seconds
#pragma once

#include <sys/types.h>

#include <chrono>
#include <map>
#include <string>
#include <vector>

#include "emask/drivers/status.hpp"

// $<TARGET_FILE:emask>, set by tests/e2e/CMakeLists.txt.
#ifndef EMASK_CLI_BINARY
#define EMASK_CLI_BINARY ""
#endif

namespace emask::e2e {

struct CliResult {
    int exit_code = -1;      // 128 + signal when a signal ended it
    bool timed_out = false;  // it was still running at the deadline and was killed
    std::string out;         // everything it wrote to stdout
    std::string err;         // and to stderr
    double seconds = 0;      // from start to exit
    std::string command;     // "emask scan --out ...", for messages

    // "emask scan ... -> exit 4 after 3.2 s; stderr: ..." (the last
    // `max_chars` of each stream), for failure messages.
    std::string describe(std::size_t max_chars = 1500) const;
};

class CliProcess {
public:
    // Spawns EMASK_CLI_BINARY ARGS... with the test's environment plus `env`
    // (replacing variables of the same name), stdin from /dev/null. Errors:
    // kInvalidArgument (no emask binary), kIo (temporary files or spawn).
    static drivers::Expected<CliProcess> start(const std::vector<std::string>& args,
                                               const std::map<std::string, std::string>& env = {});

    CliProcess(CliProcess&& other) noexcept;
    CliProcess& operator=(CliProcess&&) = delete;
    CliProcess(const CliProcess&) = delete;
    ~CliProcess();  // SIGKILL if still running, reap, remove the output files

    // Reaps the child if it has exited; true while it runs.
    bool running();
    // Ctrl-C: SIGINT to the child.
    void interrupt();
    // Waits until it exits or `timeout` passes; then SIGKILL (timed_out set).
    // Returns what it wrote and its exit code. Call once.
    CliResult wait(std::chrono::milliseconds timeout);
    // What it has written so far (while it runs).
    std::string out_so_far() const;
    std::string err_so_far() const;
    pid_t pid() const noexcept { return pid_; }
    double seconds_running() const;

private:
    CliProcess() = default;
    pid_t pid_ = -1;
    int exit_code_ = -1;
    std::string dir_;
    std::string command_;
    std::chrono::steady_clock::time_point started_;
    std::chrono::steady_clock::time_point ended_;
};

// start() + wait(): the synchronous form. A spawn failure comes back as
// exit code -1 with the reason in `err`.
CliResult run_cli(const std::vector<std::string>& args, std::chrono::milliseconds timeout,
                  const std::map<std::string, std::string>& env = {});

}  // namespace emask::e2e
