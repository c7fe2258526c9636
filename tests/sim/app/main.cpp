// emask-sim: the simulated appliance (docs/simulation.md).
//
//   emask-sim --board boards/sim/board.toml [--seed N] [endpoint flags] [--fault NAME=ARGS]...
//   emask-sim ctl [--ctl PATH | --board FILE] COMMAND...
#include <signal.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <thread>

#include "control_server.hpp"
#include "cylinder_truth.hpp"
#include "devices.hpp"
#include "emask/sim/world.hpp"
#include "sim_config.hpp"

namespace {

using emask::sim::World;
namespace app = emask::sim::app;

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

std::string help_footer() {
    std::string out =
        "\nFaults (--fault NAME=ARGS at start, or `emask-sim ctl fault NAME ARGS` at run time):\n";
    for (const emask::sim::FaultInfo& f : emask::sim::fault_catalogue()) {
        std::string head = "  " + std::string(f.name) + (f.args.empty() ? "" : " " + std::string(f.args));
        if (head.size() < 30) head.resize(30, ' ');
        out += head + " " + std::string(f.help) + "\n";
    }
    out +=
        "\nEndpoints come from the board file's device URLs ([can].bus, [gpio].chip, [camera].device,\n"
        "[usb].hid, [modbus].link) and its [sim] table; the flags above override them. They are printed\n"
        "at start-up and written to --endpoints-json once every device is up (tests wait for that file).\n"
        "Control commands: fault NAME [ARGS] | faults | status | quit\n";
    return out;
}

bool write_endpoints(const std::string& file, const nlohmann::json& json) {
    std::error_code ec;
    const auto parent = std::filesystem::path(file).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent, ec);
    const std::string tmp = file + ".tmp";
    {
        std::ofstream out(tmp);
        out << json.dump(2) << "\n";
        if (!out) return false;
    }
    // Renamed into place so a reader never sees half a file.
    return std::rename(tmp.c_str(), file.c_str()) == 0;
}

int run_ctl(const std::string& ctl_path, const std::string& board, const std::vector<std::string>& words) {
    std::string path = ctl_path;
    if (path.empty()) {
        auto config = app::load_sim_config(board);
        if (!config) {
            std::cerr << "emask-sim ctl: " << config.status().message() << "\n";
            return 2;
        }
        path = config->ctl_path;
    }
    std::string line;
    for (const std::string& w : words) line += (line.empty() ? "" : " ") + w;
    auto reply = app::send_control_command(path, line);
    if (!reply) {
        std::cerr << "emask-sim ctl: " << reply.status().message() << "\n";
        return 1;
    }
    for (const std::string& l : *reply) std::cout << l << "\n";
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App cli{
        "emask-sim: the simulated emask appliance. A virtual CiA 402 turntable drive on a userspace\n"
        "CAN bus, a libmodbus light controller (RTU over a pty pair, and TCP), virtual GPIO lines, a\n"
        "rendering camera and a USB-HID link, all speaking the real protocols to the real drivers."};
    cli.footer(help_footer());
    std::string board = "boards/sim/board.toml";
    std::uint64_t seed = 1;
    std::string can, gpio, camera, hid, ctl, modbus_tcp, modbus_rtu_link, endpoints_json, truth_dir, can_log,
        subject, scene, hid_speed, performance;
    std::vector<std::string> faults;
    double duration_s = 0;
    cli.add_option("--board", board, "Board file to read the endpoints from")->capture_default_str();
    cli.add_option("--seed", seed,
                   "Seed of every random stream (noise, ripple, drops): same seed, same world")
        ->capture_default_str();
    cli.add_option("--can", can, "simcan bus socket PATH (default: [can].bus)");
    cli.add_option("--gpio", gpio, "simgpio socket PATH (default: [gpio].chip)");
    cli.add_option("--camera", camera, "simcam socket PATH (default: [camera].device)");
    cli.add_option("--hid", hid, "hidsock socket PATH (default: [usb].hid)");
    cli.add_option("--ctl", ctl, "control socket PATH (default: [sim].ctl)");
    cli.add_option("--modbus-tcp", modbus_tcp,
                   "Modbus TCP endpoint 127.0.0.1:PORT, port 0 = any free (default: [sim].modbus_tcp)");
    cli.add_option("--modbus-rtu-link", modbus_rtu_link,
                   "symlink PATH to the Modbus RTU pty slave (default: [modbus].link)");
    cli.add_option("--endpoints-json", endpoints_json,
                   "write the endpoints to this JSON file when ready (default: [sim].endpoints_json)");
    cli.add_option("--truth", truth_dir,
                   "folder for the ground-truth files (default: [sim].truth_dir; 'none' to disable)");
    cli.add_option("--can-log", can_log, "write a candump -L style log of the bus to FILE");
    cli.add_option("--subject", subject,
                   "subject data folder (default: [sim].subject_dir; 'procedural' for the built-in head)");
    cli.add_option("--performance", performance,
                   "recorded performance that drives the face (default: [sim].performance)");
    cli.add_option("--scene", scene, "what the camera sees: auto | scan | tracking (default: [sim].scene)");
    cli.add_option("--hid-speed", hid_speed, "USB speed of the HID link: full (1 ms) | high (125 us)");
    cli.add_option("--fault", faults, "apply a fault at start, NAME=ARGS (repeatable; see below)");
    cli.add_option("--duration-s", duration_s,
                   "stop by itself after this many seconds (0 = run until signalled)");

    auto* ctl_cmd =
        cli.add_subcommand("ctl", "Send a control command to a running simulator and print the answer");
    std::string ctl_path;
    ctl_cmd->add_option("--ctl", ctl_path, "control socket PATH (default: [sim].ctl of --board)");
    ctl_cmd->add_option("--board", board, "board file naming the control socket");
    // Everything after the options is the command, verbatim (so "can.drop -1"
    // reaches the simulator, which explains the range).
    ctl_cmd->prefix_command();
    ctl_cmd->footer("COMMAND: fault NAME [ARGS] | faults | status | quit");

    CLI11_PARSE(cli, argc, argv);
    if (ctl_cmd->parsed()) {
        const std::vector<std::string> words = ctl_cmd->remaining();
        if (words.empty()) {
            std::cerr << "emask-sim ctl: no command (fault NAME [ARGS] | faults | status | quit)\n";
            return 2;
        }
        return run_ctl(ctl_path, board, words);
    }

    auto loaded = app::load_sim_config(board);
    if (!loaded) {
        std::cerr << "emask-sim: " << loaded.status().message() << "\n";
        return 2;
    }
    app::SimConfig config = *loaded;
    const auto set = [](std::string& dst, const std::string& v) {
        if (!v.empty()) dst = v;
    };
    // A socket given on the command line replaces a kernel device of the board.
    const auto set_device = [](std::string& dst, std::string& kernel_url, const std::string& v) {
        if (v.empty()) return;
        dst = v;
        kernel_url.clear();
    };
    set_device(config.can_path, config.can_kernel_url, can);
    set(config.gpio_path, gpio);
    set_device(config.camera_path, config.camera_kernel_url, camera);
    set_device(config.hid_path, config.hid_kernel_url, hid);
    set(config.ctl_path, ctl);
    set(config.modbus_rtu_link, modbus_rtu_link);
    set(config.endpoints_json, endpoints_json);
    set(config.truth_dir, truth_dir);
    set(config.can_log, can_log);
    set(config.subject_dir, subject);
    set(config.scene, scene);
    set(config.hid_speed, hid_speed);
    set(config.performance, performance);
    if (config.truth_dir == "none") config.truth_dir.clear();
    if (config.subject_dir == "procedural") config.subject_dir.clear();
    if (!modbus_tcp.empty()) {
        if (auto s = app::parse_tcp_endpoint(modbus_tcp, "--modbus-tcp", config.modbus_tcp_host,
                                             config.modbus_tcp_port);
            !s) {
            std::cerr << "emask-sim: " << s.message() << "\n";
            return 2;
        }
    }
    if (config.scene != "auto" && config.scene != "scan" && config.scene != "tracking") {
        std::cerr << "emask-sim: --scene: '" << config.scene << "' is not auto, scan or tracking\n";
        return 2;
    }
    if (config.hid_speed != "full" && config.hid_speed != "high") {
        std::cerr << "emask-sim: --hid-speed: '" << config.hid_speed << "' is not full or high\n";
        return 2;
    }

    World world(seed);
    for (const std::string& f : faults) {
        std::string name;
        std::vector<std::string> args;
        emask::drivers::Status s = emask::sim::split_fault_text(f, name, args);
        if (s) s = emask::sim::apply_fault(world, name, args);
        if (!s) {
            std::cerr << "emask-sim: --fault " << f << ": " << s.message() << "\n";
            return 2;
        }
    }

    ::signal(SIGINT, on_signal);
    ::signal(SIGTERM, on_signal);
    ::signal(SIGPIPE, SIG_IGN);

    if (!config.truth_dir.empty()) {
        // Before the devices start, so that the truth is there when a test sees the endpoints.
        if (auto s = app::write_cylinder_truth(config.truth_dir, {config.subject_dir, config.performance});
            !s) {
            std::cerr << "emask-sim: subject truth: " << s.message() << "\n";
            return 1;
        }
    }
    auto devices = app::Devices::start(world, config);
    if (!devices) {
        std::cerr << "emask-sim: " << devices.status().message() << "\n";
        return 1;
    }
    auto control = app::ControlServer::start(world, config.ctl_path, [] { g_stop.store(true); });
    if (!control) {
        std::cerr << "emask-sim: " << control.status().message() << "\n";
        return 1;
    }

    nlohmann::json json;
    json["board"] = config.board_file;
    json["seed"] = seed;
    json["pid"] = static_cast<long>(::getpid());
    json["ctl"] = config.ctl_path;
    if (!config.truth_dir.empty()) json["truth_dir"] = config.truth_dir;
    std::cout << "emask-sim: seed " << seed << ", board " << config.board_file << "\n";
    std::cout << "  ctl                " << config.ctl_path << "\n";
    for (const auto& [key, value] : (*devices)->endpoints()) {
        json[key] = value;
        std::string k = key;
        if (k.size() < 18) k.resize(18, ' ');
        std::cout << "  " << k << " " << value << "\n";
    }
    std::cout << std::flush;
    if (!config.endpoints_json.empty() && !write_endpoints(config.endpoints_json, json)) {
        std::cerr << "emask-sim: cannot write " << config.endpoints_json << "\n";
        return 1;
    }

    const auto started = std::chrono::steady_clock::now();
    while (!g_stop.load()) {
        world.run_timers(emask::drivers::monotonic_now_us());
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
        if (duration_s > 0 &&
            std::chrono::steady_clock::now() - started > std::chrono::duration<double>(duration_s))
            break;
    }
    std::cout << "emask-sim: stopping\n" << std::flush;
    control->reset();
    devices->reset();
    if (!config.endpoints_json.empty()) std::filesystem::remove(config.endpoints_json);
    return 0;
}
