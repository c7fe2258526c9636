#include "scenario.hpp"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

namespace emask::e2e {
namespace {

using drivers::Status;
using drivers::StatusCode;

std::string one_line(std::string text) {
    std::replace(text.begin(), text.end(), '\n', ' ');
    return text.size() <= 400 ? text : text.substr(0, 400) + "...";
}

}  // namespace

drivers::Expected<std::unique_ptr<Scenario>> Scenario::start(const ApplianceOptions& options) {
    auto app = Appliance::start(options);
    if (!app) return app.status();
    std::unique_ptr<Scenario> s(new Scenario());
    s->app = std::move(*app);
    // The CLI under test needs the link's one host end.
    s->app->client.reset();
    return s;
}

std::string Scenario::device_url() const { return app->host_url(); }

std::map<std::string, std::string> Scenario::cli_env() const {
    return {{"EMASK_DEVICE", device_url()}, {"EMASK_SIM_DIR", app->sim.dir()}};
}

CliResult Scenario::cli(const std::vector<std::string>& args, std::chrono::milliseconds timeout) const {
    return run_cli(args, timeout, cli_env());
}

drivers::Expected<CliProcess> Scenario::spawn(const std::vector<std::string>& args) const {
    return CliProcess::start(args, cli_env());
}

drivers::Expected<nlohmann::json> Scenario::status_json() const {
    const CliResult r = cli({"status", "--json"}, std::chrono::seconds(15));
    if (r.exit_code != 0) return Status(StatusCode::kIo, one_line(r.describe(300)));
    auto j = nlohmann::json::parse(r.out, nullptr, false);
    if (j.is_discarded() || !j.is_object())
        return Status(StatusCode::kProtocol,
                      "emask status --json printed no JSON object: " + one_line(r.out));
    return j;
}

drivers::Expected<nlohmann::json> Scenario::wait_status_json(
    const std::function<bool(const nlohmann::json&)>& pred, std::chrono::milliseconds timeout,
    std::chrono::milliseconds poll) const {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    std::string last = "(none)";
    while (true) {
        auto j = status_json();
        if (j) {
            if (pred(*j)) return j;
            last = j->dump();
        } else {
            last = j.status().message();
        }
        if (std::chrono::steady_clock::now() >= deadline) break;
        std::this_thread::sleep_for(poll);
    }
    return Status(StatusCode::kTimeout,
                  "status not reached within " + std::to_string(timeout.count()) + " ms; last: " + last);
}

drivers::Expected<host::device::DeviceClient> Scenario::host_client(std::chrono::milliseconds timeout) const {
    return host::device::DeviceClient::connect(device_url(), timeout);
}

drivers::Status Scenario::restart_daemon() {
    Status s = app->restart_daemon();
    app->client.reset();
    return s;
}

std::string Scenario::diagnostics() const { return app->diagnostics(); }

TempDir::TempDir(const std::string& prefix) {
    std::string tmpl = "/tmp/" + prefix + "-XXXXXX";
    if (::mkdtemp(tmpl.data()) != nullptr) path_ = tmpl;
}

TempDir::~TempDir() {
    if (path_.empty() || std::getenv("EMASK_KEEP_E2E_DIRS") != nullptr) return;
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
}

std::string read_text(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

bool mentions(const std::string& text, const std::string& word) {
    auto lower = [](std::string s) {
        std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
        return s;
    };
    return lower(text).find(lower(word)) != std::string::npos;
}

void report_figure(const std::string& name, double value, const char* unit) {
    std::printf("[figure] %s = %.3f %s\n", name.c_str(), value, unit);
    std::fflush(stdout);
    ::testing::Test::RecordProperty(name, std::to_string(value) + " " + unit);
}

}  // namespace emask::e2e
