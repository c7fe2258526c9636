#include "emask/drivers/sim_socket.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <string>

namespace emask::drivers {
namespace {

namespace ps = emask::protocol::sim;

Status wait_for(int fd, short events, int timeout_ms) {
    pollfd p{fd, events, 0};
    for (;;) {
        const int rc = ::poll(&p, 1, timeout_ms);
        if (rc > 0) return Status::ok();
        if (rc == 0) return Status(StatusCode::kTimeout, "timed out");
        if (errno != EINTR) return Status::from_errno(errno, "poll");
    }
}

}  // namespace

Expected<UniqueFd> connect_sim_socket(std::string_view path, ps::SimService service, ps::SimRole role,
                                      std::string_view what, int timeout_ms) {
    const std::string name(what);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    if (path.empty() || path.size() >= sizeof(addr.sun_path))
        return Status(StatusCode::kInvalidArgument, name + ": socket path must be 1.." +
                                                        std::to_string(sizeof(addr.sun_path) - 1) +
                                                        " bytes, got " + std::to_string(path.size()));
    std::memcpy(addr.sun_path, path.data(), path.size());

    UniqueFd fd(::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0));
    if (!fd) return Status::from_errno(errno, name + ": socket");
    if (::connect(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
        const int err = errno;
        if (err == ENOENT || err == ECONNREFUSED)
            return Status(StatusCode::kNotFound, name + ": no simulator listening at " + std::string(path) +
                                                     " (" + std::strerror(err) + "; is emask-sim running?)");
        if (err == EPROTOTYPE)
            return Status(StatusCode::kProtocol, name + ": " + std::string(path) +
                                                     " is not a simulator socket (not SOCK_SEQPACKET)");
        if (err == EACCES || err == EPERM)
            return Status(StatusCode::kPermission,
                          name + ": " + std::string(path) + ": " + std::strerror(err));
        return Status::from_errno(err, name + ": connect " + std::string(path));
    }
    const int flags = ::fcntl(fd.get(), F_GETFL);
    if (flags < 0 || ::fcntl(fd.get(), F_SETFL, flags | O_NONBLOCK) != 0)
        return Status::from_errno(errno, name + ": fcntl O_NONBLOCK");

    const auto hello = ps::encode_hello(ps::Hello{ps::kSimProtocolVersion, service, role});
    if (Status s = send_sim_record(fd.get(), hello, timeout_ms); !s)
        return Status(s.code(), name + ": sending the hello: " + s.message());

    std::array<std::uint8_t, ps::kWelcomeMaxBytes> buf{};
    auto n = receive_sim_record(fd.get(), buf, timeout_ms);
    if (!n) {
        if (n.status().code() == StatusCode::kTimeout)
            return Status(StatusCode::kTimeout, name + ": the simulator did not answer the hello within " +
                                                    std::to_string(timeout_ms) + " ms");
        return Status(n.status().code(), name + ": waiting for the welcome: " + n.status().message());
    }
    auto welcome = ps::decode_welcome(std::span<const std::uint8_t>(buf.data(), *n));
    if (!welcome)
        return Status(StatusCode::kProtocol, name + ": " + std::string(path) +
                                                 " did not answer like a simulator socket (" +
                                                 welcome.error().message() + ")");
    if (welcome->status != ps::WelcomeStatus::kOk) {
        std::string why = welcome->text.empty() ? ps::to_string(welcome->status) : welcome->text;
        if (welcome->status == ps::WelcomeStatus::kWrongService)
            why = std::string(path) + " is a " + ps::to_string(welcome->service) + " socket, not " +
                  ps::to_string(service) + (welcome->text.empty() ? "" : " (" + welcome->text + ")");
        return Status(StatusCode::kProtocol, name + ": refused by the simulator: " + why);
    }
    return fd;
}

Status send_sim_record(int fd, std::span<const std::uint8_t> record, int timeout_ms) {
    for (;;) {
        const ssize_t rc = ::send(fd, record.data(), record.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
        if (rc == static_cast<ssize_t>(record.size())) return Status::ok();
        if (rc >= 0) return Status(StatusCode::kIo, "short send on a SOCK_SEQPACKET socket");
        const int err = errno;
        if (err == EINTR) continue;
        if (err == EPIPE || err == ECONNRESET || err == ENOTCONN)
            return Status(StatusCode::kDisconnected, "the simulator closed the connection");
        if (err != EAGAIN && err != EWOULDBLOCK) return Status::from_errno(err, "send");
        if (timeout_ms == 0) return Status(StatusCode::kTimeout, "socket buffer full");
        if (Status s = wait_for(fd, POLLOUT, timeout_ms); !s) return s;
        timeout_ms = 0;  // one wait, then give up: callers pace themselves
    }
}

Expected<std::size_t> receive_sim_record(int fd, std::span<std::uint8_t> buffer, int timeout_ms) {
    for (;;) {
        const ssize_t rc = ::recv(fd, buffer.data(), buffer.size(), MSG_DONTWAIT | MSG_TRUNC);
        if (rc > static_cast<ssize_t>(buffer.size()))
            return Status(StatusCode::kProtocol,
                          "a record of " + std::to_string(rc) + " bytes does not fit the " +
                              std::to_string(buffer.size()) + "-byte buffer (dropped)");
        if (rc > 0) return static_cast<std::size_t>(rc);
        if (rc == 0) return Status(StatusCode::kDisconnected, "the simulator closed the connection");
        const int err = errno;
        if (err == EINTR) continue;
        if (err == ECONNRESET || err == ENOTCONN)
            return Status(StatusCode::kDisconnected, "the simulator closed the connection");
        if (err != EAGAIN && err != EWOULDBLOCK) return Status::from_errno(err, "recv");
        if (timeout_ms == 0) return Status(StatusCode::kTimeout, "no record");
        if (Status s = wait_for(fd, POLLIN, timeout_ms); !s) return s;
        timeout_ms = 0;
    }
}

}  // namespace emask::drivers
