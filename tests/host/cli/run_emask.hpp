// Runs the real `emask` binary as a child process for the CLI tests: its
// stdout and stderr captured to files, its environment the test's plus
// overrides, and optionally left running so that a test can send it SIGINT.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace emask::host::cli::testing {

struct EmaskResult {
    int exit_code = -1;  // 128 + signal when a signal ended it; -1 when it did not end in time
    std::string out;
    std::string err;
};

struct EmaskEnv {
    // Variables to set (a value) or to remove (nullopt) for the child.
    std::map<std::string, std::optional<std::string>> vars;
};

class EmaskProcess {
public:
    // Spawns EMASK_BIN with `args`. Throws std::runtime_error if it cannot.
    EmaskProcess(const std::vector<std::string>& args, const EmaskEnv& env);
    ~EmaskProcess();  // kills it if still running, removes the capture files
    EmaskProcess(const EmaskProcess&) = delete;
    EmaskProcess& operator=(const EmaskProcess&) = delete;

    void signal(int sig) const;
    // What it wrote to stderr so far.
    std::string err_so_far() const;
    // Waits up to `timeout` for the exit (SIGKILL after that: exit_code -1).
    EmaskResult wait(std::chrono::milliseconds timeout);

private:
    pid_t pid_ = -1;
    std::string dir_;
};

// Runs to the end (at most `timeout`).
EmaskResult run_emask(const std::vector<std::string>& args, const EmaskEnv& env = {},
                      std::chrono::milliseconds timeout = std::chrono::seconds(60));

// A fresh empty directory under the test temp dir.
std::string make_temp_dir(const std::string& tag);

std::string read_text(const std::string& path);

}  // namespace emask::host::cli::testing
