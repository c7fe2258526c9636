#include "emask/sim/sim_listener.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include "emask/drivers/sim_socket.hpp"

namespace emask::sim {
namespace {

namespace ps = emask::protocol::sim;
using drivers::Status;
using drivers::StatusCode;

bool someone_answers(const sockaddr_un& addr) {
    drivers::UniqueFd probe(::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0));
    return probe && ::connect(probe.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) == 0;
}

}  // namespace

drivers::Expected<SimListener> SimListener::listen(const std::string& path, ps::SimService service) {
    const std::string what = std::string(ps::to_string(service)) + " socket " + path;
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    if (path.empty() || path.size() >= sizeof(addr.sun_path))
        return Status(StatusCode::kInvalidArgument,
                      what + ": path must be 1.." + std::to_string(sizeof(addr.sun_path) - 1) + " bytes");
    std::memcpy(addr.sun_path, path.data(), path.size());

    std::error_code ec;
    const std::filesystem::path parent = std::filesystem::path(path).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent, ec);
    struct stat st {};
    if (::lstat(path.c_str(), &st) == 0) {
        if (!S_ISSOCK(st.st_mode))
            return Status(StatusCode::kInvalidArgument, what + ": a file that is not a socket is in the way");
        if (someone_answers(addr))
            return Status(StatusCode::kBusy, what + ": another simulator is already listening there");
        ::unlink(path.c_str());  // stale, from a simulator that did not shut down
    }
    drivers::UniqueFd fd(::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
    if (!fd) return Status::from_errno(errno, what + ": socket");
    if (::bind(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0)
        return Status::from_errno(errno, what + ": bind");
    if (::listen(fd.get(), 16) != 0) return Status::from_errno(errno, what + ": listen");
    return SimListener(std::move(fd), path, service);
}

SimListener::~SimListener() {
    if (fd_) ::unlink(path_.c_str());
}

drivers::Expected<AcceptedPeer> SimListener::accept_raw(int timeout_ms) {
    pollfd p{fd_.get(), POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0)
        return Status(StatusCode::kTimeout, path_ + ": no connection waiting");
    drivers::UniqueFd peer(::accept4(fd_.get(), nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK));
    if (!peer) {
        if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)
            return Status(StatusCode::kTimeout, path_ + ": no connection waiting");
        return Status::from_errno(errno, path_ + ": accept");
    }
    std::array<std::uint8_t, 64> buf{};
    auto n = drivers::receive_sim_record(peer.get(), buf, timeout_ms);
    if (!n) return Status(StatusCode::kProtocol, path_ + ": a client sent no hello: " + n.status().message());
    auto hello = ps::decode_hello(std::span<const std::uint8_t>(buf.data(), *n));
    if (!hello) {
        ps::Welcome w{ps::kSimProtocolVersion, service_, ps::WelcomeStatus::kRefused,
                      "not a simulator hello: " + hello.error().message()};
        const std::string bytes = ps::encode_welcome(w);
        (void)drivers::send_sim_record(
            peer.get(), std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()), 0);
        return Status(StatusCode::kProtocol, path_ + ": " + w.text);
    }
    return AcceptedPeer{std::move(peer), *hello};
}

Status SimListener::finish(AcceptedPeer& peer, ps::WelcomeStatus status, const std::string& why) {
    std::string text = why;
    if (status == ps::WelcomeStatus::kBadVersion)
        text = "protocol version " + std::to_string(peer.hello.version) + ", this simulator speaks " +
               std::to_string(ps::kSimProtocolVersion);
    ps::Welcome w{ps::kSimProtocolVersion, service_, status, status == ps::WelcomeStatus::kOk ? "" : text};
    const std::string bytes = ps::encode_welcome(w);
    Status sent = drivers::send_sim_record(
        peer.fd.get(), std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()), 100);
    if (status != ps::WelcomeStatus::kOk) {
        peer.fd.reset();
        return Status(StatusCode::kProtocol, path_ + ": refused a " + ps::to_string(peer.hello.service) +
                                                 " " + ps::to_string(peer.hello.role) + ": " +
                                                 ps::to_string(status) +
                                                 (text.empty() ? "" : " (" + text + ")"));
    }
    return sent;
}

drivers::Expected<AcceptedPeer> SimListener::accept(int timeout_ms) {
    return accept([](ps::SimRole, std::string&) { return ps::WelcomeStatus::kOk; }, timeout_ms);
}

}  // namespace emask::sim
