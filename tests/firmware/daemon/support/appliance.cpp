#include "appliance.hpp"

#include <sstream>

namespace emask::firmware::daemon::testing {
namespace {

namespace ph = protocol::hid;
using drivers::Status;
using drivers::StatusCode;

std::string tail(const std::string& text, std::size_t max_chars) {
    return text.size() <= max_chars ? text : "..." + text.substr(text.size() - max_chars);
}

}  // namespace

std::string describe(const ph::Status& status) {
    std::string out = ph::to_string(status.state);
    std::string bits;
    for (unsigned b = 0; b < 32; ++b) {
        if ((status.fault_bits & (1U << b)) == 0) continue;
        const char* name = ph::fault_bit_name(b);
        bits += (bits.empty() ? "" : ",") + std::string(name ? name : "reserved");
    }
    if (!bits.empty()) out += " [" + bits + "]";
    return out;
}

drivers::Expected<std::unique_ptr<Appliance>> Appliance::start(const ApplianceOptions& options) {
    sim::testing::SimProcess::Options sim_options;
    if (!options.board.empty()) sim_options.board = options.board;
    sim_options.args = options.sim_args;
    sim_options.ready_timeout = options.sim_ready_timeout;
    auto sim = sim::testing::SimProcess::start(sim_options);
    if (!sim) return Status(sim.status().code(), "emask-sim: " + sim.status().message());
    std::unique_ptr<Appliance> app(new Appliance(std::move(*sim)));
    app->options_ = options;
    auto daemon = DaemonProcess::start(app->daemon_options());
    if (!daemon) return Status(daemon.status().code(), "emaskd: " + daemon.status().message());
    app->daemon.emplace(std::move(*daemon));
    auto client = DeviceClient::connect(app->host_url(), options.connect_timeout);
    if (!client) return Status(client.status().code(), client.status().message() + "\n" + app->diagnostics());
    app->client.emplace(std::move(*client));
    if (options.idle_timeout.count() > 0) {
        auto idle = app->client->wait_status(
            [](const ph::Status& s) { return s.state == ph::DaemonState::kIdle; }, options.idle_timeout);
        if (!idle)
            return Status(idle.status().code(), "emaskd did not reach Idle: " + idle.status().message() +
                                                    "\n" + app->diagnostics());
    }
    return app;
}

Appliance::~Appliance() {
    client.reset();
    daemon.reset();
}

DaemonProcess::Options Appliance::daemon_options() const {
    DaemonProcess::Options o;
    o.board = options_.board.empty() ? std::string(EMASK_SIM_BOARD_FILE) : options_.board;
    o.env["EMASK_SIM_DIR"] = sim.dir();
    o.args = options_.daemon_args;
    return o;
}

Status Appliance::restart_daemon(std::chrono::milliseconds idle_timeout) {
    if (daemon) daemon->stop();
    daemon.reset();
    auto started = DaemonProcess::start(daemon_options());
    if (!started) return Status(started.status().code(), "emaskd: " + started.status().message());
    daemon.emplace(std::move(*started));
    if (!client) {
        auto c = DeviceClient::connect(host_url(), options_.connect_timeout);
        if (!c) return Status(c.status().code(), c.status().message() + "\n" + diagnostics());
        client.emplace(std::move(*c));
    }
    auto idle = client->wait_status([](const ph::Status& s) { return s.state == ph::DaemonState::kIdle; },
                                    idle_timeout);
    if (!idle)
        return Status(idle.status().code(), "restarted emaskd did not reach Idle: " +
                                                idle.status().message() + "\n" + diagnostics());
    return Status::ok();
}

std::string Appliance::host_url() const {
    return options_.host_url.empty() ? "hidsock:" + sim.endpoint("hid") : options_.host_url;
}

Status Appliance::ctl(const std::string& command) const {
    auto r = sim.ctl(command);
    if (!r) return Status(r.status().code(), "sim ctl '" + command + "': " + r.status().message());
    return Status::ok();
}

std::string Appliance::diagnostics(std::size_t max_chars) {
    std::ostringstream os;
    if (daemon) {
        if (daemon->running()) {
            os << "emaskd (pid " << daemon->pid() << ") is running\n";
        } else {
            os << "emaskd has exited with " << daemon->exit_code() << "\n";
        }
    }
    os << "--- emaskd output (tail) ---\n"
       << (daemon ? tail(daemon->output(), max_chars) : "(not running)")
       << "\n--- emask-sim output (tail) ---\n"
       << tail(sim.output(), max_chars / 2);
    return os.str();
}

}  // namespace emask::firmware::daemon::testing
