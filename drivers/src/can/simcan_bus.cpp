// simcan backend of CanBus; see simcan_bus.hpp for what it mirrors and why.
#include "simcan_bus.hpp"

#include <poll.h>
#include <time.h>

#include <array>
#include <cerrno>
#include <string>
#include <vector>

#include "emask/drivers/sim_socket.hpp"
#include "emask/drivers/unique_fd.hpp"
#include "emask/protocol/sim/can_wire.hpp"

namespace emask::drivers {
namespace {

namespace ps = emask::protocol::sim;

void sleep_us(std::uint32_t us) noexcept {
    timespec ts{static_cast<time_t>(us / 1'000'000), static_cast<long>(us % 1'000'000) * 1000};
    while (::nanosleep(&ts, &ts) != 0 && errno == EINTR) {
    }
}

class SimCanBus final : public CanBus {
public:
    SimCanBus(UniqueFd fd, std::string url, std::string path, std::string config_key,
              const SimCanOptions& options)
        : fd_(std::move(fd)),
          url_(std::move(url)),
          path_(std::move(path)),
          config_key_(std::move(config_key)),
          options_(options) {}

    const std::string& url() const noexcept override { return url_; }
    int fd() const noexcept override { return fd_.get(); }
    MonotonicUs now_us() const noexcept override { return monotonic_now_us(); }
    // No error frames on the simulated bus (simcan_bus.hpp), so never leaves error-active.
    CanBusState state() const noexcept override { return CanBusState::kErrorActive; }
    CanBusStats stats() const noexcept override { return stats_; }

    Status send(const CanFrame& frame) override {
        if (Status s = validate_can_frame(frame); !s) return s.prefix(url_);
        if (disconnected_) return gone();
        ps::CanRecord record;
        record.frame = frame;
        const auto bytes = ps::encode_can_record(record);
        for (int retry = 0;; ++retry) {
            Status s = send_sim_record(fd_.get(), bytes, 0);
            if (s) {
                ++stats_.frames_sent;
                return Status::ok();
            }
            if (s.code() == StatusCode::kTimeout && retry < options_.tx_retry.max_retries) {
                // The hub has not drained our socket buffer: like ENOBUFS on a full TX queue.
                sleep_us(tx_backoff_us(options_.tx_retry, retry));
                ++stats_.tx_retries;
                continue;
            }
            ++stats_.tx_failed;
            const std::string where = url_ + " (" + config_key_ + ")";
            if (s.code() == StatusCode::kDisconnected) {
                disconnected_ = true;
                return gone();
            }
            if (s.code() == StatusCode::kTimeout)
                return Status(StatusCode::kBusy, where +
                                                     ": the simulated bus does not take frames (socket "
                                                     "buffer full after " +
                                                     std::to_string(options_.tx_retry.max_retries) +
                                                     " retries): is emask-sim stalled?");
            return Status(s.code(), where + ": send: " + s.message());
        }
    }

    Expected<CanRx> receive(std::int64_t timeout_us) override {
        const MonotonicUs deadline =
            monotonic_now_us() + static_cast<MonotonicUs>(timeout_us > 0 ? timeout_us : 0);
        while (true) {
            if (disconnected_) return gone();
            std::array<std::uint8_t, ps::kCanRecordBytes + 1>
                buf{};  // +1: a longer record is refused, not cut
            auto n = receive_sim_record(fd_.get(), buf, 0);
            if (n) {
                auto record = ps::decode_can_record(std::span<const std::uint8_t>(buf.data(), *n));
                if (!record)
                    return Status(StatusCode::kProtocol, url_ +
                                                             ": the simulator sent a malformed CAN record (" +
                                                             record.error().message() + ")");
                stats_.rx_dropped = record->rx_dropped;
                if (record->own() && !receive_own_) continue;
                if (!passes(record->frame)) continue;
                CanRx rx;
                rx.frame = record->frame;
                rx.timestamp_us = record->timestamp_us;
                rx.own = record->own();
                ++stats_.frames_received;
                return rx;
            }
            const StatusCode code = n.status().code();
            if (code == StatusCode::kDisconnected) {
                disconnected_ = true;
                return gone();
            }
            if (code == StatusCode::kProtocol)
                return Status(StatusCode::kProtocol, url_ +
                                                         ": the simulator sent a record that is not a "
                                                         "CAN record (" +
                                                         n.status().message() + ")");
            if (code != StatusCode::kTimeout)
                return Status(code, url_ + ": receive: " + n.status().message());

            const MonotonicUs now = monotonic_now_us();
            if (now >= deadline) return Status(StatusCode::kTimeout, url_ + ": no CAN frame");
            const MonotonicUs wait = deadline - now;
            timespec ts{static_cast<time_t>(wait / 1'000'000), static_cast<long>(wait % 1'000'000) * 1000};
            pollfd p{fd_.get(), POLLIN, 0};
            if (::ppoll(&p, 1, &ts, nullptr) < 0 && errno != EINTR)
                return Status::from_errno(errno, url_ + ": ppoll");
            // POLLHUP without data: the next recv reads end-of-file and reports it.
        }
    }

    Status set_filters(std::span<const std::uint32_t> ids) override {
        auto filters = exact_id_filters(ids);
        if (!filters) return Status(filters.status()).prefix(url_);
        filters_ = std::move(*filters);
        return Status::ok();
    }

    Status set_receive_own(bool enable) override {
        receive_own_ = enable;
        return Status::ok();
    }

private:
    // The CAN_RAW_FILTER rule: (id & mask) == (filter & mask) for any filter;
    // no filters pass everything (the bind-time default).
    bool passes(const CanFrame& frame) const noexcept {
        if (filters_.empty()) return true;
        for (const RawCanFilter& f : filters_)
            if ((frame.can_id & f.can_mask) == (f.can_id & f.can_mask)) return true;
        return false;
    }

    Status gone() const {
        return Status(StatusCode::kDisconnected, url_ + " (" + config_key_ + "): the simulated CAN bus at " +
                                                     path_ + " closed the connection (emask-sim stopped?)");
    }

    UniqueFd fd_;
    std::string url_;
    std::string path_;
    std::string config_key_;
    SimCanOptions options_;
    std::vector<RawCanFilter> filters_;
    bool receive_own_ = false;  // the SocketCAN default
    bool disconnected_ = false;
    CanBusStats stats_;
};

}  // namespace

Expected<std::unique_ptr<CanBus>> open_simcan_bus(const DeviceUrl& url, std::string_view config_key,
                                                  const SimCanOptions& options) {
    const std::string key(config_key);
    const std::string path = url.field(0);
    if (path.empty() || url.fields.size() != 1)
        return Status(
            StatusCode::kInvalidArgument,
            key + " = \"" + url.text + "\": expected simcan:PATH, e.g. simcan:/run/emask-sim/can.sock");
    auto fd = connect_sim_socket(path, ps::SimService::kCan, ps::SimRole::kPeer, url.text + " (" + key + ")",
                                 options.connect_timeout_ms);
    if (!fd) return fd.status();
    return std::unique_ptr<CanBus>(std::make_unique<SimCanBus>(std::move(*fd), url.text, path, key, options));
}

}  // namespace emask::drivers
