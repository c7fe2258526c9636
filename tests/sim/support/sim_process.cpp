#include "sim_process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "control_server.hpp"

extern char** environ;

namespace emask::sim::testing {
namespace {

using drivers::Status;
using drivers::StatusCode;
namespace fs = std::filesystem;

std::string read_file(const std::string& path) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

}  // namespace

drivers::Expected<SimProcess> SimProcess::start(std::vector<std::string> args) {
    Options o;
    o.args = std::move(args);
    return start(o);
}

drivers::Expected<SimProcess> SimProcess::start(const Options& options) {
    char tmpl[] = "/tmp/emask-sim-test-XXXXXX";
    if (::mkdtemp(tmpl) == nullptr) return Status::from_errno(errno, "mkdtemp");
    SimProcess p;
    p.dir_ = tmpl;
    const std::string json_path = p.dir_ + "/endpoints.json";

    std::vector<std::string> argv_s{options.binary, "--board",      options.board, "--endpoints-json",
                                    json_path,      "--modbus-tcp", "127.0.0.1:0"};
    argv_s.insert(argv_s.end(), options.args.begin(), options.args.end());
    std::vector<char*> argv;
    for (std::string& s : argv_s) argv.push_back(s.data());
    argv.push_back(nullptr);

    // The child's environment: ours plus EMASK_SIM_DIR.
    std::vector<std::string> env_s;
    for (char** e = environ; *e != nullptr; ++e)
        if (std::string_view(*e).rfind("EMASK_SIM_DIR=", 0) != 0) env_s.emplace_back(*e);
    env_s.push_back("EMASK_SIM_DIR=" + p.dir_);
    std::vector<char*> envp;
    for (std::string& s : env_s) envp.push_back(s.data());
    envp.push_back(nullptr);

    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    const std::string out_path = p.dir_ + "/sim.log";
    posix_spawn_file_actions_addopen(&actions, 1, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    const int rc = ::posix_spawn(&p.pid_, argv[0], &actions, nullptr, argv.data(), envp.data());
    posix_spawn_file_actions_destroy(&actions);
    if (rc != 0) {
        p.pid_ = -1;
        return Status::from_errno(rc, "spawning " + options.binary);
    }

    const auto deadline = std::chrono::steady_clock::now() + options.ready_timeout;
    while (!fs::exists(json_path)) {
        int wstatus = 0;
        if (::waitpid(p.pid_, &wstatus, WNOHANG) == p.pid_) {
            p.exit_code_ = WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : 128 + WTERMSIG(wstatus);
            p.pid_ = -1;
            return Status(StatusCode::kProtocol, "emask-sim exited with " + std::to_string(p.exit_code_) +
                                                     " before it was ready: " + p.output());
        }
        if (std::chrono::steady_clock::now() > deadline)
            return Status(StatusCode::kTimeout, "emask-sim not ready within " +
                                                    std::to_string(options.ready_timeout.count()) +
                                                    " ms: " + p.output());
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    const auto json = nlohmann::json::parse(read_file(json_path), nullptr, false);
    if (json.is_discarded() || !json.is_object())
        return Status(StatusCode::kProtocol, json_path + " is not a JSON object");
    for (const auto& [key, value] : json.items())
        p.endpoints_[key] = value.is_string() ? value.get<std::string>() : value.dump();
    return p;
}

SimProcess::SimProcess(SimProcess&& other) noexcept
    : pid_(std::exchange(other.pid_, -1)),
      dir_(std::exchange(other.dir_, {})),
      endpoints_(std::move(other.endpoints_)),
      exit_code_(other.exit_code_) {}

SimProcess::~SimProcess() {
    stop();
    if (!dir_.empty()) {
        std::error_code ec;
        fs::remove_all(dir_, ec);
    }
}

std::string SimProcess::endpoint(const std::string& key) const {
    const auto it = endpoints_.find(key);
    return it == endpoints_.end() ? std::string() : it->second;
}

drivers::Expected<std::vector<std::string>> SimProcess::ctl(const std::string& command) const {
    return app::send_control_command(endpoint("ctl"), command);
}

int SimProcess::stop() {
    if (pid_ < 0) return exit_code_;
    ::kill(pid_, SIGTERM);
    int wstatus = 0;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    for (;;) {
        if (::waitpid(pid_, &wstatus, WNOHANG) == pid_) break;
        if (std::chrono::steady_clock::now() > deadline) {
            ::kill(pid_, SIGKILL);
            ::waitpid(pid_, &wstatus, 0);
            break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    exit_code_ = WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : 128 + WTERMSIG(wstatus);
    pid_ = -1;
    return exit_code_;
}

std::string SimProcess::output() const { return dir_.empty() ? std::string() : read_file(dir_ + "/sim.log"); }

}  // namespace emask::sim::testing
