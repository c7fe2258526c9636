// HidEndpoint on the simulator's virtual HID link; see hidsock_endpoint.hpp
// for which real behaviour each branch stands in for.
#include "hidsock_endpoint.hpp"

#include <poll.h>

#include <array>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "emask/drivers/clock.hpp"
#include "emask/drivers/sim_socket.hpp"
#include "emask/drivers/unique_fd.hpp"
#include "emask/protocol/sim/hid_wire.hpp"
#include "hid_wait.hpp"

namespace emask::drivers {
namespace {

namespace hid = emask::protocol::hid;
namespace ps = emask::protocol::sim;

std::string quoted(std::string_view config_key, std::string_view url) {
    return std::string(config_key) + " = \"" + std::string(url) + "\"";
}

// A fixed ring of N-byte reports, allocated once when the endpoint opens.
class ReportRing {
public:
    void reset(std::size_t report_bytes) {
        bytes_ = report_bytes;
        storage_.assign(kHidSockLocalQueueReports * report_bytes, 0);
        head_ = size_ = 0;
    }
    bool empty() const noexcept { return size_ == 0; }
    void clear() noexcept { head_ = size_ = 0; }
    bool push(std::span<const std::uint8_t> report) noexcept {
        if (size_ == kHidSockLocalQueueReports || report.size() != bytes_) return false;
        std::memcpy(storage_.data() + ((head_ + size_) % kHidSockLocalQueueReports) * bytes_, report.data(),
                    bytes_);
        ++size_;
        return true;
    }
    void pop(std::span<std::uint8_t> out) noexcept {
        std::memcpy(out.data(), storage_.data() + head_ * bytes_, bytes_);
        head_ = (head_ + 1) % kHidSockLocalQueueReports;
        --size_;
    }

private:
    std::vector<std::uint8_t> storage_;
    std::size_t bytes_ = 0;
    std::size_t head_ = 0;
    std::size_t size_ = 0;
};

class HidSockEndpoint final : public HidEndpoint {
public:
    HidSockEndpoint(HidSockUrl url, HidSide side, std::string config_key, const HidSockOptions& options,
                    ReportSize size)
        : url_(std::move(url)),
          side_(side),
          config_key_(std::move(config_key)),
          options_(options),
          size_(size) {
        local_.reset(hid::report_bytes(size_));
    }

    const std::string& url() const noexcept override { return url_.url; }
    HidSide side() const noexcept override { return side_; }
    ReportSize report_size() const noexcept override { return size_; }
    int fd() const noexcept override { return fd_.get(); }
    HidLinkState state() const noexcept override {
        if (!fd_) return HidLinkState::kDown;
        return status_ == ps::HidLinkStatus::kUp ? HidLinkState::kUp : HidLinkState::kNoPeer;
    }
    HidEndpointStats stats() const noexcept override { return stats_; }

    // Connects and waits for the hub's first kLink. Errors: see open_hidsock_endpoint.
    Status connect_link() {
        close_link();
        const std::string what = quoted(config_key_, url_.url);
        const auto role = side_ == HidSide::kDevice ? ps::SimRole::kDevice : ps::SimRole::kHost;
        auto fd =
            connect_sim_socket(url_.path, ps::SimService::kHid, role, what, options_.connect_timeout_ms);
        if (!fd) return fd.status();
        if (side_ == HidSide::kDevice) {
            const ps::HidConfig config{ps::speed_for(size_), size_};
            auto n = ps::encode_hid_config(record_, config);
            if (Status s =
                    send_sim_record(fd->get(), std::span(record_.data(), *n), options_.connect_timeout_ms);
                !s)
                return s.prefix(what + ": sending the link config");
        }
        auto got = receive_sim_record(fd->get(), record_, options_.connect_timeout_ms);
        if (!got) return Status(got.status()).prefix(what + ": waiting for the link state");
        auto rec = ps::decode_hid_record(std::span<const std::uint8_t>(record_.data(), *got));
        if (!rec || rec->type != ps::HidRecordType::kLink) {
            return Status(StatusCode::kProtocol,
                          what + ": the simulator's first record is not a link state (" +
                              (rec ? std::string(ps::to_string(rec->type)) : rec.error().message()) + ")");
        }
        const ps::HidLink& link = rec->link;
        if (side_ == HidSide::kHost) {
            if (link.status != ps::HidLinkStatus::kUp) {
                return Status(
                    StatusCode::kNotFound,
                    what + ": no appliance on the virtual HID link at " + url_.path + " (" +
                        (link.status == ps::HidLinkStatus::kUnplugged
                             ? "the virtual cable is unplugged: fault hid.unplug; hid.replug puts it back"
                             : "no device end is connected: is the simulated appliance's daemon running?") +
                        ")");
            }
            const std::size_t theirs = hid::report_bytes(link.config.report_size);
            if (!opened_once_ && !url_.report_size && link.config.report_size != size_) {
                size_ = link.config.report_size;  // as hidapi learns it from the descriptor
                local_.reset(theirs);
            }
            if (link.config.report_size != size_) {
                return Status(StatusCode::kProtocol,
                              what + ": the appliance uses " + std::to_string(theirs) +
                                  "-byte reports, not " + std::to_string(hid::report_bytes(size_)) +
                                  (opened_once_ ? " (it came back at another speed; open the endpoint again)"
                                                : " (drop the size from the URL, or make it match)"));
            }
        }
        fd_ = std::move(*fd);
        apply_link(rec->generation, link);
        opened_once_ = true;
        return Status::ok();
    }

    Status send(std::span<const std::uint8_t> report, std::int32_t timeout_ms) override {
        if (Status s = validate_outgoing_report(report, size_, side_); !s) return s.prefix(url_.url);
        if (!fd_ && !look_again()) return not_delivered(gone_status());
        const HidWaitDeadline deadline(timeout_ms);
        if (Status s = drain(); !s) return not_delivered(std::move(s));
        while (true) {
            if (!fd_) return not_delivered(gone_status());
            if (status_ != ps::HidLinkStatus::kUp) return not_delivered(no_peer_status());
            if (!in_flight_) break;
            const int wait_ms = deadline.remaining_ms();
            if (wait_ms == 0) return not_delivered(timeout_status(timeout_ms));
            pollfd p{fd_.get(), POLLIN, 0};
            const int r = ::poll(&p, 1, wait_ms);
            if (r < 0 && errno != EINTR) return not_delivered(Status::from_errno(errno, url_.url + ": poll"));
            if (r == 0) return not_delivered(timeout_status(timeout_ms));
            if (Status s = drain(); !s) return not_delivered(std::move(s));
        }
        auto n = ps::encode_hid_report(record_, generation_, report);
        if (!n) return not_delivered(Status(StatusCode::kIo, url_.url + ": " + n.error().message()));
        Status sent = send_sim_record(fd_.get(), std::span(record_.data(), *n), 0);
        if (!sent) {
            if (sent.code() == StatusCode::kDisconnected) {
                close_link();
                return not_delivered(gone_status());
            }
            return not_delivered(sent.prefix(url_.url));
        }
        in_flight_ = true;
        ++stats_.reports_sent;
        keep_readable();
        return Status::ok();
    }

    Expected<std::size_t> receive(std::span<std::uint8_t> buffer, std::int32_t timeout_ms) override {
        if (Status s = check_receive_buffer(buffer.size(), report_size(), url_.url); !s) return s;
        const std::size_t n_bytes = report_bytes();
        if (!fd_ && !look_again()) return gone_status();
        if (!local_.empty()) return deliver_local(buffer);
        const HidWaitDeadline deadline(timeout_ms);
        while (true) {
            auto got = receive_sim_record(fd_.get(), record_, 0);
            if (!got) {
                const StatusCode code = got.status().code();
                if (code == StatusCode::kTimeout) {
                    const int wait_ms = deadline.remaining_ms();
                    if (wait_ms == 0) return hid_receive_timeout();
                    pollfd p{fd_.get(), POLLIN, 0};
                    const int r = ::poll(&p, 1, wait_ms);
                    if (r < 0 && errno != EINTR) return Status::from_errno(errno, url_.url + ": poll");
                    if (r == 0) return hid_receive_timeout();
                    continue;
                }
                if (code == StatusCode::kDisconnected) {
                    close_link();
                    return gone_status();
                }
                if (code == StatusCode::kProtocol) ++stats_.reports_malformed;  // longer than any record
                return Status(got.status()).prefix(url_.url);
            }
            const std::span<const std::uint8_t> bytes(record_.data(), *got);
            auto rec = ps::decode_hid_record(bytes);
            if (!rec) return malformed(bytes.size(), rec.error());
            if (rec->type == ps::HidRecordType::kReport) {
                if (rec->generation != generation_) continue;  // for a link that is gone
                if (rec->report.size() != n_bytes) {
                    ++stats_.reports_malformed;
                    return check_received_length(rec->report.size(), size_).prefix(url_.url);
                }
                std::memcpy(buffer.data(), rec->report.data(), n_bytes);
                return delivered();
            }
            if (Status s = apply_signal(*rec); !s) return s;
            if (!fd_) return gone_status();
        }
    }

    Status reopen() override {
        Status s = connect_link();
        if (s) ++stats_.reopens;
        return s;
    }

private:
    void close_link() {
        fd_.reset();
        status_ = ps::HidLinkStatus::kNoPeer;
        in_flight_ = false;
        wake_pending_ = false;
        local_.clear();  // f_hid frees unread OUT requests on disable; hidraw's queue dies with its fd
    }

    void apply_link(std::uint32_t generation, const ps::HidLink& link) {
        generation_ = generation;
        status_ = link.status;
        // A new link generation: whatever was in flight is gone (f_hid's IN
        // request completes with -ESHUTDOWN; unread OUT requests are freed).
        in_flight_ = false;
        local_.clear();
        // The hub only keeps the host end while the device is attached.
        if (side_ == HidSide::kHost && link.status != ps::HidLinkStatus::kUp) close_link();
    }

    // Handles every record but a report. Errors: kProtocol for records the
    // hub must not send.
    Status apply_signal(const ps::HidRecord& rec) {
        switch (rec.type) {
            case ps::HidRecordType::kLink: apply_link(rec.generation, rec.link); return Status::ok();
            case ps::HidRecordType::kCollected:
                if (rec.generation == generation_) in_flight_ = false;
                return Status::ok();
            case ps::HidRecordType::kWake: wake_pending_ = false; return Status::ok();
            case ps::HidRecordType::kReport: return Status::ok();
            case ps::HidRecordType::kConfig:
            case ps::HidRecordType::kRead: break;
        }
        return Status(StatusCode::kProtocol, url_.url + ": the simulator sent a " + ps::to_string(rec.type) +
                                                 " record, which only an end sends");
    }

    // Reads every record waiting without blocking. Reports are kept locally
    // for receive(). Errors: kProtocol for a malformed record; kIo.
    Status drain() {
        while (fd_) {
            auto got = receive_sim_record(fd_.get(), record_, 0);
            if (!got) {
                const StatusCode code = got.status().code();
                if (code == StatusCode::kTimeout) return Status::ok();
                if (code == StatusCode::kDisconnected) {
                    close_link();
                    return Status::ok();  // the caller reports the link as gone
                }
                return Status(got.status()).prefix(url_.url);
            }
            const std::span<const std::uint8_t> bytes(record_.data(), *got);
            auto rec = ps::decode_hid_record(bytes);
            if (!rec) return malformed(bytes.size(), rec.error());
            if (rec->type == ps::HidRecordType::kReport) {
                if (rec->generation != generation_) continue;
                // The hub never has more unread reports with us than the local
                // ring holds; one that does not fit is counted, not kept.
                if (!local_.push(rec->report)) ++stats_.reports_malformed;
                continue;
            }
            if (Status s = apply_signal(*rec); !s) return s;
        }
        return Status::ok();
    }

    // Reports read past by send() sit in the local ring, where poll() on the
    // socket cannot see them: ask the hub to echo a kWake so the socket reads
    // as ready until receive() has taken them.
    void keep_readable() {
        if (!fd_ || local_.empty() || wake_pending_) return;
        auto n = ps::encode_hid_signal(signal_, ps::HidRecordType::kWake, generation_);
        if (send_sim_record(fd_.get(), std::span(signal_.data(), *n), 0)) wake_pending_ = true;
    }

    Expected<std::size_t> deliver_local(std::span<std::uint8_t> buffer) {
        local_.pop(buffer);
        return delivered();
    }

    // Tells the hub a report was read (the queue slot is free again).
    std::size_t delivered() {
        ++stats_.reports_received;
        auto n = ps::encode_hid_signal(signal_, ps::HidRecordType::kRead, generation_);
        // If the hub is gone the next call finds out; the report is still good.
        (void)send_sim_record(fd_.get(), std::span(signal_.data(), *n), 0);
        keep_readable();
        return report_bytes();
    }

    Status malformed(std::size_t length, const emask::protocol::DecodeError& error) {
        if (error.field != nullptr && std::strcmp(error.field, "HidReport.length") == 0) {
            ++stats_.reports_malformed;
            const std::size_t report =
                length > ps::kHidRecordHeaderBytes ? length - ps::kHidRecordHeaderBytes : 0;
            return check_received_length(report, size_).prefix(url_.url);
        }
        return Status(StatusCode::kProtocol,
                      url_.url + ": malformed record from the simulator: " + error.message());
    }

    bool look_again() {
        const MonotonicUs now = monotonic_now_us();
        const auto interval_us =
            static_cast<MonotonicUs>(options_.reopen_interval_ms > 0 ? options_.reopen_interval_ms : 0) *
            1000U;
        if (looked_ && now - last_look_us_ < interval_us) return false;
        looked_ = true;
        last_look_us_ = now;
        if (!connect_link()) return false;
        ++stats_.reopens;
        return true;
    }

    Status not_delivered(Status status) {
        ++stats_.reports_not_delivered;
        return status;
    }

    Status timeout_status(std::int32_t timeout_ms) const {
        const std::string ms = std::to_string(timeout_ms < 0 ? 0 : timeout_ms);
        if (side_ == HidSide::kDevice)
            return Status(StatusCode::kTimeout,
                          url_.url + ": the host has not collected the previous report within " + ms +
                              " ms (is the host end polling?)");
        return Status(StatusCode::kTimeout,
                      url_.url + ": the appliance has not taken the previous Output report within " + ms +
                          " ms (is its daemon reading commands? f_hid holds only 4 unread)");
    }

    Status no_peer_status() const {
        return Status(
            StatusCode::kDisconnected,
            url_.url + ": no host: " +
                (status_ == ps::HidLinkStatus::kUnplugged
                     ? "the virtual cable is unplugged (fault hid.unplug; hid.replug puts it back)"
                     : "no host end is attached to the virtual HID link (is a host program running?)"));
    }

    Status gone_status() const {
        if (side_ == HidSide::kHost)
            return Status(StatusCode::kDisconnected,
                          url_.url + ": the appliance is gone from the virtual HID link at " + url_.path +
                              " (unplugged or its daemon stopped); it is reopened when it is back");
        return Status(StatusCode::kDisconnected,
                      url_.url + ": the simulator at " + url_.path +
                          " is gone (is emask-sim running?); it is reconnected when "
                          "it is back");
    }

    HidSockUrl url_;
    HidSide side_;
    std::string config_key_;
    HidSockOptions options_;
    ReportSize size_;
    UniqueFd fd_;
    std::uint32_t generation_ = 0;
    ps::HidLinkStatus status_ = ps::HidLinkStatus::kNoPeer;
    bool in_flight_ = false;
    bool wake_pending_ = false;
    bool opened_once_ = false;
    ReportRing local_;
    std::array<std::uint8_t, ps::kHidRecordMaxBytes> record_{};
    std::array<std::uint8_t, ps::kHidSignalBytes> signal_{};
    HidEndpointStats stats_;
    bool looked_ = false;
    MonotonicUs last_look_us_ = 0;
};

}  // namespace

Expected<std::unique_ptr<HidEndpoint>> open_hidsock_endpoint(const HidSockUrl& url, HidSide side,
                                                             std::string_view config_key,
                                                             const HidSockOptions& options) {
    // The host side learns N from the first link record (connect_link).
    const ReportSize size = url.report_size.value_or(ReportSize::kHighSpeed);
    auto ep = std::make_unique<HidSockEndpoint>(url, side, std::string(config_key), options, size);
    if (Status s = ep->connect_link(); !s) return s;
    return std::unique_ptr<HidEndpoint>(std::move(ep));
}

}  // namespace emask::drivers
