#include "control_server.hpp"

#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <numbers>
#include <sstream>

namespace emask::sim::app {
namespace {

using drivers::Status;
using drivers::StatusCode;
using drivers::UniqueFd;

Status make_address(const std::string& path, sockaddr_un& addr) {
    addr = {};
    addr.sun_family = AF_UNIX;
    if (path.empty() || path.size() >= sizeof(addr.sun_path))
        return Status(StatusCode::kInvalidArgument, "control socket " + path + ": path must be 1.." +
                                                        std::to_string(sizeof(addr.sun_path) - 1) + " bytes");
    std::memcpy(addr.sun_path, path.data(), path.size());
    return Status::ok();
}

std::string light_line(const World& world, LightChannel ch) {
    const LightChannelTruth t = world.light.get(ch);
    std::ostringstream os;
    os << "light." << protocol::modbus::to_string(ch) << " enabled=" << (t.enabled ? 1 : 0)
       << " output_on=" << (t.output_on ? 1 : 0) << " intensity_permille=" << t.intensity_permille
       << " strobe=" << protocol::modbus::to_string(t.strobe_mode) << " width_us=" << t.strobe_width_us
       << " temperature_c=" << t.temperature_c << " faults=0x" << std::hex << t.fault_bits;
    return os.str();
}

}  // namespace

Status run_control_command(World& world, const std::string& line, std::vector<std::string>& reply,
                           bool& quit_requested) {
    std::istringstream in(line);
    std::string verb;
    in >> verb;
    if (verb == "fault") {
        std::string rest;
        std::getline(in, rest);
        std::string name;
        std::vector<std::string> args;
        if (Status s = split_fault_text(rest, name, args); !s) return s;
        return apply_fault(world, name, args);
    }
    if (verb == "faults") {
        reply = describe_faults(world);
        return Status::ok();
    }
    if (verb == "status") {
        const TurntableSample t = world.turntable.latest();
        std::ostringstream os;
        os << "turntable t_us=" << t.t_us << " angle_deg=" << t.angle_rad * 180.0 / std::numbers::pi
           << " velocity_deg_per_s=" << t.velocity_rad_per_s * 180.0 / std::numbers::pi;
        reply.push_back(os.str());
        for (LightChannel ch : protocol::modbus::kAllLightChannels) reply.push_back(light_line(world, ch));
        std::string lines = "gpio";
        for (SimLine l : kAllSimLines)
            lines += std::string(" ") + line_name(l) + "=" + (world.gpio.level(l) ? "1" : "0");
        reply.push_back(lines);
        return Status::ok();
    }
    if (verb == "quit") {
        quit_requested = true;
        return Status::ok();
    }
    if (verb.empty()) return Status(StatusCode::kInvalidArgument, "empty command");
    return Status(StatusCode::kInvalidArgument,
                  "unknown command '" + verb + "' (known: fault NAME [ARGS], faults, status, quit)");
}

drivers::Expected<std::unique_ptr<ControlServer>> ControlServer::start(World& world, const std::string& path,
                                                                       std::function<void()> on_quit) {
    sockaddr_un addr{};
    if (Status s = make_address(path, addr); !s) return s;
    std::error_code ec;
    const auto parent = std::filesystem::path(path).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent, ec);
    struct stat st {};
    if (::lstat(path.c_str(), &st) == 0) {
        if (!S_ISSOCK(st.st_mode))
            return Status(StatusCode::kInvalidArgument,
                          "control socket " + path + ": a non-socket file is in the way");
        UniqueFd probe(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
        if (probe && ::connect(probe.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) == 0)
            return Status(StatusCode::kBusy,
                          "control socket " + path + ": another simulator is running there");
        ::unlink(path.c_str());
    }
    UniqueFd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
    if (!fd) return Status::from_errno(errno, "control socket " + path + ": socket");
    if (::bind(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0)
        return Status::from_errno(errno, "control socket " + path + ": bind");
    if (::listen(fd.get(), 8) != 0) return Status::from_errno(errno, "control socket " + path + ": listen");
    auto server =
        std::unique_ptr<ControlServer>(new ControlServer(world, path, std::move(fd), std::move(on_quit)));
    if (!server->wake_) return Status::from_errno(errno, "control socket: eventfd");
    server->thread_ = std::thread([s = server.get()] { s->run(); });
    return server;
}

ControlServer::ControlServer(World& world, std::string path, UniqueFd listener, std::function<void()> on_quit)
    : world_(world),
      path_(std::move(path)),
      listener_(std::move(listener)),
      wake_(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK)),
      on_quit_(std::move(on_quit)) {}

ControlServer::~ControlServer() {
    const std::uint64_t one = 1;
    if (wake_) (void)!::write(wake_.get(), &one, sizeof(one));
    if (thread_.joinable()) thread_.join();
    ::unlink(path_.c_str());
}

void ControlServer::run() {
    struct Client {
        UniqueFd fd;
        std::string pending;
    };
    std::vector<Client> clients;
    for (;;) {
        std::vector<pollfd> fds{{wake_.get(), POLLIN, 0}, {listener_.get(), POLLIN, 0}};
        for (const Client& c : clients) fds.push_back({c.fd.get(), POLLIN, 0});
        if (::poll(fds.data(), fds.size(), -1) < 0 && errno != EINTR) return;
        if (fds[0].revents != 0) return;
        // Only the clients that were polled have revents; one accepted below
        // is read on the next round.
        const std::size_t polled = clients.size();
        for (std::size_t i = 0; i < polled; ++i) {
            if (fds[i + 2].revents == 0) continue;
            Client& c = clients[i];
            char buf[1024];
            const ssize_t n = ::recv(c.fd.get(), buf, sizeof(buf), 0);
            if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) {
                c.fd.reset();
                continue;
            }
            if (n < 0) continue;
            c.pending.append(buf, static_cast<std::size_t>(n));
            if (c.pending.size() > 4096) {  // nobody types that much: not a control client
                c.fd.reset();
                continue;
            }
            for (auto nl = c.pending.find('\n'); nl != std::string::npos; nl = c.pending.find('\n')) {
                const std::string line = c.pending.substr(0, nl);
                c.pending.erase(0, nl + 1);
                std::vector<std::string> reply;
                bool quit = false;
                const Status s = run_control_command(world_, line, reply, quit);
                std::string out;
                for (const std::string& r : reply) out += r + "\n";
                out += s ? "ok\n" : "error: " + s.message() + "\n";
                (void)!::send(c.fd.get(), out.data(), out.size(), MSG_NOSIGNAL);
                if (quit && on_quit_) on_quit_();
            }
        }
        std::erase_if(clients, [](const Client& c) { return !c.fd; });
        if ((fds[1].revents & POLLIN) != 0) {
            UniqueFd c(::accept4(listener_.get(), nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK));
            if (c && clients.size() < 16) clients.push_back(Client{std::move(c), {}});
        }
    }
}

drivers::Expected<std::vector<std::string>> send_control_command(const std::string& path,
                                                                 const std::string& line, int timeout_ms) {
    sockaddr_un addr{};
    if (Status s = make_address(path, addr); !s) return s;
    UniqueFd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
    if (!fd) return Status::from_errno(errno, "socket");
    if (::connect(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0)
        return Status(StatusCode::kNotFound, "no simulator control socket at " + path + " (" +
                                                 std::strerror(errno) + "; is emask-sim running?)");
    const std::string out = line + "\n";
    if (::send(fd.get(), out.data(), out.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(out.size()))
        return Status::from_errno(errno, "control socket " + path + ": send");
    std::string in;
    for (;;) {
        pollfd p{fd.get(), POLLIN, 0};
        const int rc = ::poll(&p, 1, timeout_ms);
        if (rc == 0)
            return Status(StatusCode::kTimeout, "the simulator at " + path + " did not answer in time");
        if (rc < 0) {
            if (errno == EINTR) continue;
            return Status::from_errno(errno, "poll");
        }
        char buf[4096];
        const ssize_t n = ::recv(fd.get(), buf, sizeof(buf), 0);
        if (n <= 0)
            return Status(StatusCode::kIo, "the simulator at " + path + " closed the control connection");
        in.append(buf, static_cast<std::size_t>(n));
        // The reply ends with a line "ok" or "error: ...".
        std::vector<std::string> lines;
        std::istringstream is(in);
        std::string l;
        while (std::getline(is, l)) lines.push_back(l);
        if (in.empty() || in.back() != '\n' || lines.empty()) continue;
        const std::string last = lines.back();
        lines.pop_back();
        if (last == "ok") return lines;
        if (last.rfind("error: ", 0) == 0) return Status(StatusCode::kProtocol, last.substr(7));
    }
}

}  // namespace emask::sim::app
