#include "raw_hid_host.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <utility>

#include "emask/protocol/sim/hello.hpp"
#include "emask/protocol/sim/hid_wire.hpp"

namespace emask::e2e {
namespace {

namespace ps = protocol::sim;
using drivers::Status;
using drivers::StatusCode;

constexpr std::size_t kHeaderBytes = 8;  // type, 3 reserved, generation u32 LE (docs/sim/hid.md §2)

std::array<std::uint8_t, kHeaderBytes> header(std::uint8_t type, std::uint32_t generation) {
    return {type,
            0,
            0,
            0,
            static_cast<std::uint8_t>(generation),
            static_cast<std::uint8_t>(generation >> 8),
            static_cast<std::uint8_t>(generation >> 16),
            static_cast<std::uint8_t>(generation >> 24)};
}

// One message, waiting up to `wait_ms`; 0 bytes = end of file.
drivers::Expected<std::vector<std::uint8_t>> receive(int fd, int wait_ms) {
    pollfd p{fd, POLLIN, 0};
    const int r = ::poll(&p, 1, wait_ms);
    if (r < 0) return Status::from_errno(errno, "hidsock poll");
    if (r == 0) return Status(StatusCode::kTimeout, "nothing within " + std::to_string(wait_ms) + " ms");
    std::vector<std::uint8_t> buf(4096);
    const ssize_t n = ::recv(fd, buf.data(), buf.size(), 0);
    if (n < 0) {
        if (errno == ECONNRESET) return std::vector<std::uint8_t>{};
        return Status::from_errno(errno, "hidsock recv");
    }
    buf.resize(static_cast<std::size_t>(n));
    return buf;
}

}  // namespace

drivers::Expected<RawHidHost> RawHidHost::connect(const std::string& socket_path) {
    RawHidHost h;
    h.fd_ = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
    if (h.fd_ < 0) return Status::from_errno(errno, "hidsock socket");
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    if (socket_path.size() >= sizeof addr.sun_path)
        return Status(StatusCode::kInvalidArgument, socket_path + ": path too long");
    std::memcpy(addr.sun_path, socket_path.c_str(), socket_path.size() + 1);
    if (::connect(h.fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0)
        return Status::from_errno(errno, "connecting to " + socket_path);
    const auto hello =
        ps::encode_hello(ps::Hello{ps::kSimProtocolVersion, ps::SimService::kHid, ps::SimRole::kHost});
    if (Status s = h.send_message(hello); !s) return s;
    auto welcome_bytes = receive(h.fd_, 3000);
    if (!welcome_bytes) return welcome_bytes.status();
    auto welcome = ps::decode_welcome(*welcome_bytes);
    if (!welcome)
        return Status(StatusCode::kProtocol, socket_path + ": Welcome: " + welcome.error().message());
    if (welcome->status != ps::WelcomeStatus::kOk)
        return Status(StatusCode::kNotFound, socket_path + ": refused: " + welcome->text);
    auto link_bytes = receive(h.fd_, 3000);
    if (!link_bytes) return link_bytes.status();
    if (link_bytes->empty())
        return Status(StatusCode::kNotFound, socket_path + ": the hub hung up (no device end?)");
    auto rec = ps::decode_hid_record(*link_bytes);
    if (!rec) return Status(StatusCode::kProtocol, socket_path + ": first record: " + rec.error().message());
    if (rec->type != ps::HidRecordType::kLink || rec->link.status != ps::HidLinkStatus::kUp)
        return Status(StatusCode::kNotFound, socket_path + ": the link is not up");
    h.generation_ = rec->generation;
    h.report_bytes_ = protocol::hid::report_bytes(rec->link.config.report_size);
    return h;
}

RawHidHost::RawHidHost(RawHidHost&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), report_bytes_(other.report_bytes_), generation_(other.generation_) {}

RawHidHost::~RawHidHost() {
    if (fd_ >= 0) ::close(fd_);
}

Status RawHidHost::send_message(std::span<const std::uint8_t> bytes) {
    const ssize_t n = ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL);
    if (n < 0) {
        if (errno == EPIPE || errno == ECONNRESET)
            return Status(StatusCode::kDisconnected, "the hub hung up");
        return Status::from_errno(errno, "hidsock send");
    }
    return Status::ok();
}

Status RawHidHost::send_report(std::span<const std::uint8_t> report) {
    const auto h = header(0x02, generation_);
    std::vector<std::uint8_t> record(h.begin(), h.end());
    record.insert(record.end(), report.begin(), report.end());
    return send_message(record);
}

RawHidSeen RawHidHost::read_for(std::chrono::milliseconds how_long) {
    RawHidSeen seen;
    const auto deadline = std::chrono::steady_clock::now() + how_long;
    while (!seen.closed) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0) break;
        auto msg = receive(fd_, static_cast<int>(left.count()));
        if (!msg) {
            if (msg.status().code() == StatusCode::kTimeout) break;
            seen.closed = true;  // a socket error ends the connection as surely as EOF
            break;
        }
        if (msg->empty()) {
            seen.closed = true;
            break;
        }
        auto rec = ps::decode_hid_record(*msg);
        if (!rec) {
            ++seen.other;
            continue;
        }
        switch (rec->type) {
            case ps::HidRecordType::kReport: {
                seen.reports.emplace_back(rec->report.begin(), rec->report.end());
                const auto read = header(0x04, rec->generation);
                (void)send_message(read);  // its queue slot is free again
                break;
            }
            case ps::HidRecordType::kCollected: ++seen.collected; break;
            case ps::HidRecordType::kLink:
                ++seen.links;
                generation_ = rec->generation;
                break;
            default: ++seen.other; break;
        }
    }
    return seen;
}

}  // namespace emask::e2e
