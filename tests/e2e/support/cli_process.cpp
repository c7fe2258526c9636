#include "cli_process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string_view>
#include <thread>
#include <utility>

extern char** environ;

namespace emask::e2e {
namespace {

using drivers::Status;
using drivers::StatusCode;

std::string read_whole_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

std::string tail(const std::string& text, std::size_t max_chars) {
    return text.size() <= max_chars ? text : "..." + text.substr(text.size() - max_chars);
}

int exit_code_of(int wstatus) { return WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : 128 + WTERMSIG(wstatus); }

double seconds_between(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
}

}  // namespace

std::string CliResult::describe(std::size_t max_chars) const {
    std::ostringstream os;
    os << command << " -> ";
    if (timed_out) {
        os << "still running after " << seconds << " s (killed)";
    } else {
        os << "exit " << exit_code << " after " << seconds << " s";
    }
    os << "\n--- stderr ---\n" << tail(err, max_chars) << "\n--- stdout ---\n" << tail(out, max_chars);
    return os.str();
}

drivers::Expected<CliProcess> CliProcess::start(const std::vector<std::string>& args,
                                                const std::map<std::string, std::string>& env) {
    const std::string binary = EMASK_CLI_BINARY;
    if (binary.empty())
        return Status(StatusCode::kInvalidArgument, "no emask binary given (is the emask target built?)");
    char tmpl[] = "/tmp/emask-e2e-cli-XXXXXX";
    if (::mkdtemp(tmpl) == nullptr) return Status::from_errno(errno, "emask CLI output folder");

    CliProcess p;
    p.dir_ = tmpl;
    std::vector<std::string> argv_s{binary};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    p.command_ = "emask";
    for (const std::string& a : args) p.command_ += " " + a;
    std::vector<char*> argv;
    for (std::string& s : argv_s) argv.push_back(s.data());
    argv.push_back(nullptr);

    std::vector<std::string> env_s;
    for (char** e = environ; *e != nullptr; ++e) {
        const std::string_view entry(*e);
        const std::string name(entry.substr(0, entry.find('=')));
        if (env.count(name) == 0) env_s.emplace_back(entry);
    }
    for (const auto& [name, value] : env) env_s.push_back(name + "=" + value);
    std::vector<char*> envp;
    for (std::string& s : env_s) envp.push_back(s.data());
    envp.push_back(nullptr);

    const std::string out_path = p.dir_ + "/stdout";
    const std::string err_path = p.dir_ + "/stderr";
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 1, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    p.started_ = std::chrono::steady_clock::now();
    const int rc = ::posix_spawn(&p.pid_, argv[0], &actions, nullptr, argv.data(), envp.data());
    posix_spawn_file_actions_destroy(&actions);
    if (rc != 0) {
        p.pid_ = -1;
        return Status::from_errno(rc, "spawning " + binary);
    }
    return p;
}

CliProcess::CliProcess(CliProcess&& other) noexcept
    : pid_(std::exchange(other.pid_, -1)),
      exit_code_(other.exit_code_),
      dir_(std::exchange(other.dir_, {})),
      command_(std::move(other.command_)),
      started_(other.started_),
      ended_(other.ended_) {}

CliProcess::~CliProcess() {
    if (pid_ > 0) {
        ::kill(pid_, SIGKILL);
        int wstatus = 0;
        ::waitpid(pid_, &wstatus, 0);
    }
    if (!dir_.empty()) {
        std::error_code ec;
        std::filesystem::remove_all(dir_, ec);
    }
}

bool CliProcess::running() {
    if (pid_ <= 0) return false;
    int wstatus = 0;
    const pid_t r = ::waitpid(pid_, &wstatus, WNOHANG);
    if (r == pid_) {
        exit_code_ = exit_code_of(wstatus);
        ended_ = std::chrono::steady_clock::now();
        pid_ = -1;
        return false;
    }
    return true;
}

void CliProcess::interrupt() {
    if (running()) ::kill(pid_, SIGINT);
}

CliResult CliProcess::wait(std::chrono::milliseconds timeout) {
    CliResult r;
    r.command = command_;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (running() && std::chrono::steady_clock::now() < deadline)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (running()) {
        r.timed_out = true;
        ::kill(pid_, SIGKILL);
        int wstatus = 0;
        ::waitpid(pid_, &wstatus, 0);
        exit_code_ = exit_code_of(wstatus);
        ended_ = std::chrono::steady_clock::now();
        pid_ = -1;
    }
    r.exit_code = exit_code_;
    r.seconds = seconds_between(started_, ended_);
    r.out = out_so_far();
    r.err = err_so_far();
    return r;
}

std::string CliProcess::out_so_far() const { return dir_.empty() ? "" : read_whole_file(dir_ + "/stdout"); }
std::string CliProcess::err_so_far() const { return dir_.empty() ? "" : read_whole_file(dir_ + "/stderr"); }

double CliProcess::seconds_running() const {
    return seconds_between(started_, pid_ > 0 ? std::chrono::steady_clock::now() : ended_);
}

CliResult run_cli(const std::vector<std::string>& args, std::chrono::milliseconds timeout,
                  const std::map<std::string, std::string>& env) {
    auto p = CliProcess::start(args, env);
    if (!p) {
        CliResult r;
        r.command = "emask";
        for (const std::string& a : args) r.command += " " + a;
        r.err = p.status().message();
        return r;
    }
    return p->wait(timeout);
}

}  // namespace emask::e2e
