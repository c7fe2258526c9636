// Server side of the simulator's sockets: a listening Unix SOCK_SEQPACKET
// socket that accepts a connection only after a valid Hello for its service
// (emask/protocol/sim/hello.hpp). Each virtual device owns one.
#pragma once

#include <string>

#include "emask/drivers/status.hpp"
#include "emask/drivers/unique_fd.hpp"
#include "emask/protocol/sim/hello.hpp"

namespace emask::sim {

struct AcceptedPeer {
    drivers::UniqueFd fd;  // non-blocking, close-on-exec; the Welcome is already sent
    protocol::sim::Hello hello;
};

class SimListener {
public:
    // Binds and listens at `path` (a stale socket file there is replaced;
    // any other file is refused; the parent folder is created). Errors:
    // kInvalidArgument (path too long), kBusy (another emask-sim answers at
    // `path`), kPermission, kIo.
    static drivers::Expected<SimListener> listen(const std::string& path, protocol::sim::SimService service);

    SimListener(SimListener&&) noexcept = default;
    SimListener& operator=(SimListener&&) noexcept = default;
    ~SimListener();  // removes the socket file

    int fd() const noexcept { return fd_.get(); }  // POLLIN: a connection is waiting
    const std::string& path() const noexcept { return path_; }

    // Accepts one waiting connection and reads its Hello (waiting at most
    // timeout_ms for it). `accept_role` decides whether the role is
    // acceptable now: return kOk, or kRoleTaken / kRefused with `why` set.
    // A peer that fails the handshake is answered with the reason and closed.
    // Errors: kTimeout (no connection waiting / no hello in time), kProtocol
    // (the peer failed the handshake; the message says why), kIo.
    template <typename AcceptRole>
    drivers::Expected<AcceptedPeer> accept(AcceptRole&& accept_role, int timeout_ms = 1000);
    drivers::Expected<AcceptedPeer> accept(int timeout_ms = 1000);

private:
    SimListener(drivers::UniqueFd fd, std::string path, protocol::sim::SimService service)
        : fd_(std::move(fd)), path_(std::move(path)), service_(service) {}
    drivers::Expected<AcceptedPeer> accept_raw(int timeout_ms);
    drivers::Status finish(AcceptedPeer& peer, protocol::sim::WelcomeStatus status, const std::string& why);

    drivers::UniqueFd fd_;
    std::string path_;
    protocol::sim::SimService service_;
};

template <typename AcceptRole>
drivers::Expected<AcceptedPeer> SimListener::accept(AcceptRole&& accept_role, int timeout_ms) {
    auto peer = accept_raw(timeout_ms);
    if (!peer) return peer;
    std::string why;
    protocol::sim::WelcomeStatus status = protocol::sim::check_hello(peer->hello, service_);
    if (status == protocol::sim::WelcomeStatus::kOk) status = accept_role(peer->hello.role, why);
    if (drivers::Status s = finish(*peer, status, why); !s) return s;
    return peer;
}

}  // namespace emask::sim
