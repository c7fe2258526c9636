// SocketCAN backend of CanBus; see socketcan.hpp for what it sets up and why.
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <net/if_arp.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>

#include <cerrno>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <string>

#include "emask/drivers/socketcan.hpp"
#include "emask/drivers/unique_fd.hpp"

namespace emask::drivers {

// Our portable constants and frame type must be the kernel's.
static_assert(kCanEffFlag == CAN_EFF_FLAG && kCanRtrFlag == CAN_RTR_FLAG && kCanErrFlag == CAN_ERR_FLAG);
static_assert(kCanSffMask == CAN_SFF_MASK && kCanEffMask == CAN_EFF_MASK);
static_assert(can_err::kTxTimeout == CAN_ERR_TX_TIMEOUT && can_err::kLostArb == CAN_ERR_LOSTARB);
static_assert(can_err::kController == CAN_ERR_CRTL && can_err::kProtocol == CAN_ERR_PROT);
static_assert(can_err::kTransceiver == CAN_ERR_TRX && can_err::kNoAck == CAN_ERR_ACK);
static_assert(can_err::kBusOff == CAN_ERR_BUSOFF && can_err::kBusError == CAN_ERR_BUSERROR);
static_assert(can_err::kRestarted == CAN_ERR_RESTARTED);
static_assert(can_err::kCtrlRxWarning == CAN_ERR_CRTL_RX_WARNING &&
              can_err::kCtrlTxPassive == CAN_ERR_CRTL_TX_PASSIVE);
#ifdef CAN_ERR_CNT  // older uAPI headers lack the error-counter class; the value is fixed
static_assert(can_err::kCounters == CAN_ERR_CNT);
#endif
#ifdef CAN_ERR_CRTL_ACTIVE
static_assert(can_err::kCtrlActive == CAN_ERR_CRTL_ACTIVE);
#endif
static_assert(sizeof(CanFrame) == sizeof(struct can_frame), "CanFrame must be layout-compatible");
static_assert(offsetof(CanFrame, can_id) == offsetof(struct can_frame, can_id));
static_assert(offsetof(CanFrame, len) == offsetof(struct can_frame, can_dlc));
static_assert(offsetof(CanFrame, data) == offsetof(struct can_frame, data));

std::uint32_t tx_backoff_us(const TxRetryPolicy& policy, int retry) noexcept {
    std::uint64_t wait = policy.first_backoff_us;
    for (int i = 0; i < retry && wait < policy.max_backoff_us; ++i) wait *= 2;
    return static_cast<std::uint32_t>(wait < policy.max_backoff_us ? wait : policy.max_backoff_us);
}

std::uint64_t tx_backoff_budget_us(const TxRetryPolicy& policy) noexcept {
    std::uint64_t total = 0;
    for (int i = 0; i < policy.max_retries; ++i) total += tx_backoff_us(policy, i);
    return total;
}

MonotonicUs realtime_to_monotonic_us(std::int64_t frame_realtime_ns, std::int64_t now_realtime_ns,
                                     std::int64_t now_monotonic_ns) noexcept {
    std::int64_t age_ns = now_realtime_ns - frame_realtime_ns;
    if (age_ns < 0) age_ns = 0;
    std::int64_t mono_ns = now_monotonic_ns - age_ns;
    if (mono_ns < 0) mono_ns = 0;
    return static_cast<MonotonicUs>(mono_ns / 1000);
}

Expected<std::vector<RawCanFilter>> exact_id_filters(std::span<const std::uint32_t> ids) {
    std::vector<RawCanFilter> out;
    out.reserve(ids.size());
    for (const std::uint32_t id : ids) {
        const bool eff = (id & kCanEffFlag) != 0;
        const std::uint32_t bare = id & ~kCanEffFlag;
        if ((id & (kCanRtrFlag | kCanErrFlag)) != 0 || bare > (eff ? kCanEffMask : kCanSffMask)) {
            char buf[96];
            std::snprintf(buf, sizeof buf, "CAN filter id 0x%08x does not fit a%s data frame id", id,
                          eff ? " 29-bit" : "n 11-bit");
            return Status(StatusCode::kInvalidArgument, buf);
        }
        out.push_back({id, (eff ? kCanEffMask : kCanSffMask) | kCanEffFlag | kCanRtrFlag});
    }
    return out;
}

std::string no_such_can_interface_message(std::string_view ifname, std::string_view url,
                                          std::string_view config_key) {
    return "no such CAN interface " + std::string(ifname) + " (" + std::string(config_key) + " = " +
           std::string(url) + "; is the interface up? see boards/README.md)";
}

namespace {

std::int64_t clock_ns(clockid_t id) noexcept {
    timespec ts{};
    ::clock_gettime(id, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void sleep_us(std::uint32_t us) noexcept {
    timespec ts{static_cast<time_t>(us / 1'000'000), static_cast<long>(us % 1'000'000) * 1000};
    while (::nanosleep(&ts, &ts) != 0 && errno == EINTR) {
    }
}

class SocketCanBus final : public CanBus {
public:
    SocketCanBus(UniqueFd fd, std::string url, std::string ifname, std::string config_key,
                 const SocketCanOptions& options, bool kernel_timestamps)
        : fd_(std::move(fd)),
          url_(std::move(url)),
          ifname_(std::move(ifname)),
          config_key_(std::move(config_key)),
          options_(options),
          kernel_timestamps_(kernel_timestamps) {}

    const std::string& url() const noexcept override { return url_; }
    int fd() const noexcept override { return fd_.get(); }
    MonotonicUs now_us() const noexcept override { return monotonic_now_us(); }
    CanBusState state() const noexcept override { return state_; }
    CanBusStats stats() const noexcept override { return stats_; }

    Status send(const CanFrame& frame) override {
        if (Status s = validate_can_frame(frame); !s) return s.prefix(url_);
        int retry = 0;
        while (true) {
            const ssize_t n = ::write(fd_.get(), &frame, sizeof(struct can_frame));
            if (n == static_cast<ssize_t>(sizeof(struct can_frame))) {
                ++stats_.frames_sent;
                return Status::ok();
            }
            const int err = n < 0 ? errno : EIO;
            if (err == EINTR) continue;
            // ENOBUFS: the interface queue is full (write never blocks for it);
            // EAGAIN: our socket send buffer is. Both clear as frames go out.
            if ((err == ENOBUFS || err == EAGAIN) && retry < options_.tx_retry.max_retries) {
                sleep_us(tx_backoff_us(options_.tx_retry, retry));
                ++retry;
                ++stats_.tx_retries;
                continue;
            }
            ++stats_.tx_failed;
            return send_error(err);
        }
    }

    Expected<CanRx> receive(std::int64_t timeout_us) override {
        const MonotonicUs deadline =
            monotonic_now_us() + static_cast<MonotonicUs>(timeout_us > 0 ? timeout_us : 0);
        while (true) {
            CanRx rx;
            const int err = read_one(rx);
            if (err == 0) return rx;
            if (err != EAGAIN && err != EWOULDBLOCK && err != EINTR) {
                if (err == ENETDOWN || err == ENODEV)
                    return Status(StatusCode::kDisconnected,
                                  url_ + ": CAN interface " + ifname_ + " went down");
                return Status::from_errno(err, url_ + ": recvmsg");
            }
            const MonotonicUs now = monotonic_now_us();
            if (now >= deadline) return Status(StatusCode::kTimeout, url_ + ": no CAN frame");
            const MonotonicUs wait = deadline - now;
            timespec ts{static_cast<time_t>(wait / 1'000'000), static_cast<long>(wait % 1'000'000) * 1000};
            pollfd p{fd_.get(), POLLIN, 0};
            const int r = ::ppoll(&p, 1, &ts, nullptr);
            if (r < 0 && errno != EINTR) return Status::from_errno(errno, url_ + ": ppoll");
            if (r > 0 && (p.revents & (POLLERR | POLLHUP | POLLNVAL)) != 0 && (p.revents & POLLIN) == 0)
                return Status(StatusCode::kDisconnected, url_ + ": CAN socket error (interface removed?)");
        }
    }

    Status set_filters(std::span<const std::uint32_t> ids) override {
        auto filters = exact_id_filters(ids);
        if (!filters) return Status(filters.status()).prefix(url_);
        std::vector<struct can_filter> raw;
        raw.reserve(filters->size());
        for (const auto& f : *filters) raw.push_back({f.can_id, f.can_mask});
        if (raw.empty()) raw.push_back({0, 0});  // one match-all filter: the bind-time default
        if (::setsockopt(fd_.get(), SOL_CAN_RAW, CAN_RAW_FILTER, raw.data(),
                         static_cast<socklen_t>(raw.size() * sizeof(struct can_filter))) != 0)
            return Status::from_errno(errno, url_ + ": setsockopt(CAN_RAW_FILTER)");
        return Status::ok();
    }

    Status set_receive_own(bool enable) override {
        const int on = enable ? 1 : 0;
        if (::setsockopt(fd_.get(), SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &on, sizeof on) != 0)
            return Status::from_errno(errno, url_ + ": setsockopt(CAN_RAW_RECV_OWN_MSGS)");
        return Status::ok();
    }

private:
    // Reads one frame if one is queued; returns 0 or an errno.
    int read_one(CanRx& rx) {
        // CanFrame is layout-compatible with struct can_frame (asserted above),
        // so the kernel writes straight into it.
        iovec iov{&rx.frame, sizeof(struct can_frame)};
        alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))];
        msghdr msg{};
        msg.msg_iov = &iov;
        msg.msg_iovlen = 1;
        msg.msg_control = control;
        msg.msg_controllen = sizeof control;
        const ssize_t n = ::recvmsg(fd_.get(), &msg, MSG_DONTWAIT);
        if (n < 0) return errno;
        const std::int64_t now_rt = clock_ns(CLOCK_REALTIME);
        const std::int64_t now_mono = clock_ns(CLOCK_MONOTONIC);
        if (n != static_cast<ssize_t>(sizeof(struct can_frame))) return EAGAIN;  // not classic CAN: skip

        rx.timestamp_us = static_cast<MonotonicUs>(now_mono / 1000);
        for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
            if (c->cmsg_level != SOL_SOCKET) continue;
            if (c->cmsg_type == SCM_TIMESTAMPNS && kernel_timestamps_) {
                timespec ts{};
                std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
                const std::int64_t frame_rt =
                    static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
                rx.timestamp_us = realtime_to_monotonic_us(frame_rt, now_rt, now_mono);
                // The conversion reads two clocks, a few µs apart (tens under
                // emulation), so two frames stamped µs apart could come out
                // in the wrong order: one bus's stamps never decrease.
                if (rx.timestamp_us < last_rx_us_) rx.timestamp_us = last_rx_us_;
                last_rx_us_ = rx.timestamp_us;
            } else if (c->cmsg_type == SO_RXQ_OVFL) {
                std::uint32_t dropped = 0;  // cumulative since the socket opened
                std::memcpy(&dropped, CMSG_DATA(c), sizeof dropped);
                stats_.rx_dropped = dropped;
            }
        }
        rx.own = (msg.msg_flags & MSG_CONFIRM) != 0;
        rx.error = decode_can_error(rx.frame.can_id, rx.frame.data);
        if (rx.error) {
            state_ = next_can_bus_state(state_, *rx.error);
            ++stats_.error_frames;
        } else {
            ++stats_.frames_received;
        }
        return 0;
    }

    Status send_error(int err) const {
        const std::string where = url_ + " (" + config_key_ + ")";
        if (err == ENOBUFS || err == EAGAIN) {
            if (state_ == CanBusState::kBusOff)
                return Status(StatusCode::kDisconnected,
                              where + ": CAN controller is bus-off (restart: ip link set " + ifname_ +
                                  " type can restart, or set restart-ms)");
            return Status(StatusCode::kBusy,
                          where + ": CAN TX queue stays full (ENOBUFS) after " +
                              std::to_string(options_.tx_retry.max_retries) +
                              " retries: is another node ACKing, is the bitrate right, is the controller " +
                              to_string(state_) + "? (raise txqueuelen if traffic is bursty)");
        }
        if (err == ENETDOWN || err == ENODEV)
            return Status(StatusCode::kDisconnected, where + ": CAN interface " + ifname_ + " is down");
        return Status::from_errno(err, where + ": write");
    }

    UniqueFd fd_;
    std::string url_;
    std::string ifname_;
    std::string config_key_;
    SocketCanOptions options_;
    bool kernel_timestamps_;
    CanBusState state_ = CanBusState::kErrorActive;
    CanBusStats stats_;
    MonotonicUs last_rx_us_ = 0;  // the newest kernel stamp handed out
};

}  // namespace

Expected<std::unique_ptr<CanBus>> open_socketcan_bus(const DeviceUrl& url, std::string_view config_key,
                                                     const SocketCanOptions& options) {
    const std::string key(config_key);
    const std::string ifname = url.field(0);
    if (ifname.empty() || url.fields.size() != 1)
        return Status(StatusCode::kInvalidArgument,
                      key + " = \"" + url.text + "\": expected socketcan:IFACE, e.g. socketcan:can0");
    if (ifname.size() >= IFNAMSIZ)
        return Status(StatusCode::kInvalidArgument, key + " = \"" + url.text +
                                                        "\": interface name longer than " +
                                                        std::to_string(IFNAMSIZ - 1) + " characters");

    // Look the interface up before creating the CAN socket, so a missing can0
    // is reported as such even on a kernel without CAN support.
    const unsigned index = ::if_nametoindex(ifname.c_str());
    if (index == 0)
        return Status(StatusCode::kNotFound, no_such_can_interface_message(ifname, url.text, key));

    UniqueFd fd(::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW));
    if (!fd) {
        const int err = errno;
        if (err == EAFNOSUPPORT || err == EPROTONOSUPPORT)
            return Status(StatusCode::kUnsupported, key + " = " + url.text +
                                                        ": this kernel has no SocketCAN raw sockets "
                                                        "(modprobe can-raw; see boards/README.md)");
        return Status::from_errno(err, key + " = " + url.text + ": socket(PF_CAN)");
    }

    ifreq ifr{};
    std::memcpy(ifr.ifr_name, ifname.c_str(), ifname.size() + 1);
    if (::ioctl(fd.get(), SIOCGIFHWADDR, &ifr) == 0 && ifr.ifr_hwaddr.sa_family != ARPHRD_CAN)
        return Status(StatusCode::kUnsupported,
                      key + " = " + url.text + ": interface " + ifname + " is not a CAN interface");
    if (::ioctl(fd.get(), SIOCGIFFLAGS, &ifr) == 0 && (ifr.ifr_flags & IFF_UP) == 0)
        return Status(StatusCode::kDisconnected, key + " = " + url.text + ": CAN interface " + ifname +
                                                     " is down (ip link set " + ifname +
                                                     " up type can bitrate ...; see boards/README.md)");

    const can_err_mask_t err_mask = options.error_classes & CAN_ERR_MASK;
    if (::setsockopt(fd.get(), SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) != 0)
        return Status::from_errno(errno, key + " = " + url.text + ": setsockopt(CAN_RAW_ERR_FILTER)");
    const int on = 1;
    // Without kernel timestamps we stamp at read time, which adds our own
    // scheduling latency; keep going rather than refuse the bus.
    const bool kernel_timestamps = ::setsockopt(fd.get(), SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) == 0;
    (void)::setsockopt(fd.get(), SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on);  // counts drops; optional

    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = static_cast<int>(index);
    if (::bind(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
        const int err = errno;
        if (err == ENODEV)
            return Status(StatusCode::kNotFound, no_such_can_interface_message(ifname, url.text, key));
        return Status::from_errno(err, key + " = " + url.text + ": bind to " + ifname);
    }
    return std::unique_ptr<CanBus>(
        std::make_unique<SocketCanBus>(std::move(fd), url.text, ifname, key, options, kernel_timestamps));
}

}  // namespace emask::drivers
