// The virtual HID link's hub; see virtual_hid.hpp and docs/sim/hid.md.
#include "emask/sim/virtual_hid.hpp"

#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <mutex>
#include <thread>

#include "emask/drivers/clock.hpp"
#include "emask/drivers/sim_socket.hpp"
#include "emask/drivers/unique_fd.hpp"
#include "emask/protocol/sim/hid_wire.hpp"
#include "emask/sim/sim_listener.hpp"

namespace emask::sim {
namespace {

namespace hid = emask::protocol::hid;
namespace ps = emask::protocol::sim;
using drivers::monotonic_now_us;
using drivers::MonotonicUs;
using drivers::Status;
using drivers::StatusCode;
using drivers::UniqueFd;

// Room for a full report queue plus the link, collected and wake records
// that may sit behind it.
constexpr std::size_t kOutboundRecords = 64 + 16;

// Records waiting to be written to one end, in order. Fixed storage: nothing
// is allocated per report.
class RecordQueue {
public:
    RecordQueue() : storage_(kOutboundRecords * ps::kHidRecordMaxBytes) {}
    bool empty() const noexcept { return size_ == 0; }
    void clear() noexcept { head_ = size_ = 0; }
    // A slot to encode the next record into, or an empty span when full.
    std::span<std::uint8_t> slot() noexcept {
        if (size_ == kOutboundRecords) return {};
        return std::span(storage_.data() + ((head_ + size_) % kOutboundRecords) * ps::kHidRecordMaxBytes,
                         ps::kHidRecordMaxBytes);
    }
    void commit(std::size_t length) noexcept {
        lengths_[(head_ + size_) % kOutboundRecords] = length;
        ++size_;
    }
    std::span<const std::uint8_t> front() const noexcept {
        return std::span(storage_.data() + head_ * ps::kHidRecordMaxBytes, lengths_[head_]);
    }
    void pop() noexcept {
        head_ = (head_ + 1) % kOutboundRecords;
        --size_;
    }

private:
    std::vector<std::uint8_t> storage_;
    std::array<std::size_t, kOutboundRecords> lengths_{};
    std::size_t head_ = 0;
    std::size_t size_ = 0;
};

// One report slot on the bus: f_hid's IN request, or the host's OUT transfer.
struct Slot {
    bool full = false;
    MonotonicUs arrived_us = 0;
    std::array<std::uint8_t, hid::report_bytes(hid::ReportSize::kHighSpeed)> bytes{};
    std::size_t length = 0;
};

struct End {
    UniqueFd fd;
    RecordQueue outbound;
    std::uint32_t outstanding = 0;  // reports queued for or sent to this end, not yet read
    Slot slot;                      // its one report in flight towards the other end
    std::int64_t last_poll = -1;    // the interval index of the last poll of that slot
};

}  // namespace

class VirtualHidLink::Impl {
public:
    Impl(World& world, const VirtualHidLinkOptions& options, SimListener listener, UniqueFd stop)
        : world_(world), options_(options), listener_(std::move(listener)), stop_(std::move(stop)) {
        epoch_us_ = monotonic_now_us();
        seen_unplugged_ = world_.faults.hid_unplugged.load();
        seen_plug_serial_ = world_.faults.hid_plug_serial.load();
        stats_.link_generation = generation_;
    }

    void run_in_thread() {
        thread_ = std::thread([this] { loop(); });
    }

    ~Impl() {
        const std::uint64_t one = 1;
        (void)!::write(stop_.get(), &one, sizeof one);
        if (thread_.joinable()) thread_.join();
    }

    VirtualHidLinkStats stats() const {
        const std::lock_guard lock(mutex_);
        return stats_;
    }
    bool device_attached() const noexcept { return device_attached_.load(); }
    bool host_attached() const noexcept { return host_attached_.load(); }
    const std::string& path() const noexcept { return listener_.path(); }

private:
    template <typename F>
    void count(F&& f) {
        const std::lock_guard lock(mutex_);
        f(stats_);
    }

    bool plugged() const noexcept { return !seen_unplugged_; }
    bool link_up() const noexcept { return device_.fd && configured_ && host_.fd && plugged(); }

    std::uint32_t interval_us() const noexcept {
        return options_.interval_us != 0 ? options_.interval_us : ps::default_interval_us(config_.speed);
    }

    ps::HidLink link_for_device() const {
        ps::HidLink link;
        link.status = !plugged() ? ps::HidLinkStatus::kUnplugged
                                 : (host_.fd ? ps::HidLinkStatus::kUp : ps::HidLinkStatus::kNoPeer);
        link.has_config = true;
        link.config = config_;
        link.interval_us = interval_us();
        return link;
    }

    // Encodes a record into `end`'s queue. A full queue means the end is far
    // behind what the limits allow: counted as a protocol error, not kept.
    template <typename Encode>
    void enqueue(End& end, Encode&& encode) {
        std::span<std::uint8_t> slot = end.outbound.slot();
        if (slot.empty()) {
            count([](VirtualHidLinkStats& s) { ++s.protocol_errors; });
            return;
        }
        auto n = encode(slot);
        if (n) end.outbound.commit(*n);
    }
    void enqueue_signal(End& end, ps::HidRecordType type) {
        enqueue(end,
                [&](std::span<std::uint8_t> out) { return ps::encode_hid_signal(out, type, generation_); });
    }
    void enqueue_link(End& end, const ps::HidLink& link) {
        enqueue(end,
                [&](std::span<std::uint8_t> out) { return ps::encode_hid_link(out, generation_, link); });
    }

    // Writes what the socket takes now; the rest waits for POLLOUT.
    void flush(End& end) {
        while (end.fd && !end.outbound.empty()) {
            Status s = drivers::send_sim_record(end.fd.get(), end.outbound.front(), 0);
            if (s.code() == StatusCode::kTimeout) return;
            end.outbound.pop();  // sent, or the end is gone (its EOF is handled on POLLIN/POLLHUP)
            if (!s) return;
        }
    }

    // Every link change: a new generation, in-flight reports and queues reset
    // (f_hid completes its requests with -ESHUTDOWN; hidraw's queue dies with
    // its fd), and the device is told.
    void new_generation() {
        ++generation_;
        for (End* end : {&device_, &host_}) {
            end->outbound.clear();
            end->outstanding = 0;
            end->slot.full = false;
        }
        count([&](VirtualHidLinkStats& s) { s.link_generation = generation_; });
        if (device_.fd && configured_) enqueue_link(device_, link_for_device());
        if (host_.fd) enqueue_link(host_, host_link());
        host_attached_.store(link_up());
    }

    ps::HidLink host_link() const {
        ps::HidLink link = link_for_device();
        if (!configured_ || !device_.fd) {
            link.has_config = false;
            link.interval_us = 0;
            link.status = plugged() ? ps::HidLinkStatus::kNoPeer : ps::HidLinkStatus::kUnplugged;
        } else if (!plugged()) {
            link.status = ps::HidLinkStatus::kUnplugged;
        } else {
            link.status = ps::HidLinkStatus::kUp;
        }
        return link;
    }

    void close_host() {
        if (!host_.fd) return;
        host_.fd.reset();
        host_.outbound.clear();
    }

    void close_device() {
        device_.fd.reset();
        device_.outbound.clear();
        configured_ = false;
        device_attached_.store(false);
        close_host();  // the host sees the device vanish, as on a real unplug
    }

    void accept_one() {
        auto peer = listener_.accept(
            [this](ps::SimRole role, std::string& why) {
                if (role == ps::SimRole::kDevice && device_.fd) {
                    why = "a device end is already connected to this virtual HID link";
                    return ps::WelcomeStatus::kRoleTaken;
                }
                if (role == ps::SimRole::kHost && host_.fd) {
                    why = "a host end is already connected to this virtual HID link";
                    return ps::WelcomeStatus::kRoleTaken;
                }
                if (role == ps::SimRole::kPeer) {
                    why = "a hidsock link takes role device or host, not peer";
                    return ps::WelcomeStatus::kRefused;
                }
                return ps::WelcomeStatus::kOk;
            },
            200);
        if (!peer) {
            if (peer.status().code() != StatusCode::kTimeout)
                count([](VirtualHidLinkStats& s) { ++s.connections_refused; });
            return;
        }
        if (peer->hello.role == ps::SimRole::kDevice) {
            device_.fd = std::move(peer->fd);
            configured_ = false;  // its first record must be the config
            return;
        }
        if (!configured_ || !plugged()) {
            // Nothing on the cable: like hidapi finding no device. Say why, then hang up.
            count([](VirtualHidLinkStats& s) { ++s.host_refused_no_device; });  // before the host can see it
            host_.fd = std::move(peer->fd);
            enqueue_link(host_, host_link());
            flush(host_);
            close_host();
            return;
        }
        host_.fd = std::move(peer->fd);
        count([](VirtualHidLinkStats& s) { ++s.host_connects; });
        new_generation();
    }

    void protocol_error(End& end) {
        count([](VirtualHidLinkStats& s) { ++s.protocol_errors; });
        if (&end == &device_) {
            close_device();
        } else {
            close_host();
        }
        new_generation();
    }

    void on_readable(End& end) {
        std::array<std::uint8_t, ps::kHidRecordMaxBytes> buf{};
        // Bounded per wake-up so that one chatty end cannot starve the other.
        for (int i = 0; i < 64 && end.fd; ++i) {
            auto got = drivers::receive_sim_record(end.fd.get(), buf, 0);
            if (!got) {
                if (got.status().code() == StatusCode::kTimeout) return;
                if (got.status().code() == StatusCode::kProtocol) {
                    protocol_error(end);
                    return;
                }
                // EOF or error: the end went away.
                if (&end == &device_) {
                    close_device();
                } else {
                    close_host();
                }
                new_generation();
                return;
            }
            auto rec = ps::decode_hid_record(std::span<const std::uint8_t>(buf.data(), *got));
            if (!rec) {
                protocol_error(end);
                return;
            }
            handle(end, *rec);
        }
    }

    void handle(End& end, const ps::HidRecord& rec) {
        const bool is_device = &end == &device_;
        if (is_device && !configured_) {
            if (rec.type != ps::HidRecordType::kConfig) {
                protocol_error(end);
                return;
            }
            config_ = rec.config;
            configured_ = true;
            device_attached_.store(true);
            count([](VirtualHidLinkStats& s) { ++s.device_connects; });
            new_generation();
            return;
        }
        switch (rec.type) {
            case ps::HidRecordType::kReport: {
                const bool fits = rec.report.size() == hid::report_bytes(config_.report_size);
                if (rec.generation != generation_ || !link_up() || !fits || end.slot.full) {
                    // Sent for a link that has changed, or (slot full) a report
                    // sent without waiting for kCollected: not delivered.
                    count([&](VirtualHidLinkStats& s) {
                        ++(is_device ? s.in_reports_discarded : s.out_reports_discarded);
                    });
                    return;
                }
                end.slot.full = true;
                end.slot.arrived_us = monotonic_now_us();
                end.slot.length = rec.report.size();
                std::memcpy(end.slot.bytes.data(), rec.report.data(), rec.report.size());
                count(
                    [&](VirtualHidLinkStats& s) { ++(is_device ? s.in_reports_sent : s.out_reports_sent); });
                return;
            }
            case ps::HidRecordType::kRead:
                if (rec.generation == generation_ && end.outstanding > 0) --end.outstanding;
                return;
            case ps::HidRecordType::kWake: enqueue_signal(end, ps::HidRecordType::kWake); return;
            case ps::HidRecordType::kConfig:
            case ps::HidRecordType::kCollected:
            case ps::HidRecordType::kLink: protocol_error(end); return;
        }
    }

    // The first poll of `slot` the bus makes: the first interval boundary at
    // or after its arrival, and after the previous poll of that endpoint.
    std::int64_t poll_index(const End& from) const {
        const auto interval = static_cast<std::int64_t>(interval_us());
        const auto since = static_cast<std::int64_t>(from.slot.arrived_us - epoch_us_);
        const std::int64_t at_arrival = (since + interval - 1) / interval;
        return std::max(at_arrival, from.last_poll + 1);
    }
    MonotonicUs poll_time_us(std::int64_t index) const {
        return epoch_us_ + static_cast<MonotonicUs>(index) * interval_us();
    }

    // Runs the polls that are due. IN: the host controller takes the report
    // whether or not the host program reads; hidraw drops it when its queue is
    // full. OUT: the device NAKs while its OUT requests are all unread.
    void run_polls(MonotonicUs now) {
        if (!link_up()) return;
        if (device_.slot.full) {
            const std::int64_t index = poll_index(device_);
            if (poll_time_us(index) <= now) {
                device_.last_poll = index;
                device_.slot.full = false;
                if (host_.outstanding < options_.host_queue_reports) {
                    const std::span<const std::uint8_t> report(device_.slot.bytes.data(),
                                                               device_.slot.length);
                    enqueue(host_, [&](std::span<std::uint8_t> out) {
                        return ps::encode_hid_report(out, generation_, report);
                    });
                    ++host_.outstanding;
                    count([&](VirtualHidLinkStats& s) {
                        ++s.in_reports_delivered;
                        s.host_queue_max_reports =
                            std::max<std::uint64_t>(s.host_queue_max_reports, host_.outstanding);
                    });
                } else {
                    count([](VirtualHidLinkStats& s) { ++s.in_reports_dropped_host_full; });
                }
                enqueue_signal(device_, ps::HidRecordType::kCollected);
            }
        }
        if (host_.slot.full) {
            const std::int64_t index = poll_index(host_);
            if (poll_time_us(index) <= now) {
                host_.last_poll = index;
                if (device_.outstanding < options_.device_out_queue_reports) {
                    host_.slot.full = false;
                    const std::span<const std::uint8_t> report(host_.slot.bytes.data(), host_.slot.length);
                    enqueue(device_, [&](std::span<std::uint8_t> out) {
                        return ps::encode_hid_report(out, generation_, report);
                    });
                    ++device_.outstanding;
                    count([](VirtualHidLinkStats& s) { ++s.out_reports_delivered; });
                    enqueue_signal(host_, ps::HidRecordType::kCollected);
                } else {
                    count([](VirtualHidLinkStats& s) { ++s.out_polls_nak; });
                }
            }
        }
    }

    // hid.unplug / hid.replug. A bumped serial with the cable still in means
    // it was pulled and put back between two looks: both edges happen.
    void check_faults() {
        const bool unplugged = world_.faults.hid_unplugged.load();
        const std::uint32_t serial = world_.faults.hid_plug_serial.load();
        if (unplugged == seen_unplugged_ && serial == seen_plug_serial_) return;
        seen_plug_serial_ = serial;
        if (!seen_unplugged_) {  // the cable was in: pull it
            seen_unplugged_ = true;
            close_host();
            count([](VirtualHidLinkStats& s) { ++s.unplugs; });
            new_generation();
        }
        if (!unplugged) {
            seen_unplugged_ = false;
            count([](VirtualHidLinkStats& s) { ++s.replugs; });
            new_generation();
        }
    }

    // When the next due poll is, or 0 when none is pending.
    MonotonicUs next_poll_us() const {
        if (!link_up()) return 0;
        MonotonicUs next = 0;
        if (device_.slot.full) next = poll_time_us(poll_index(device_));
        if (host_.slot.full) {
            const MonotonicUs t = poll_time_us(poll_index(host_));
            if (next == 0 || t < next) next = t;
        }
        return next;
    }

    void loop() {
        while (true) {
            check_faults();
            run_polls(monotonic_now_us());
            flush(device_);
            flush(host_);

            std::array<pollfd, 4> fds{};
            fds[0] = {stop_.get(), POLLIN, 0};
            fds[1] = {listener_.fd(), POLLIN, 0};
            fds[2] = {device_.fd.get(), static_cast<short>(POLLIN | (device_.outbound.empty() ? 0 : POLLOUT)),
                      0};
            fds[3] = {host_.fd.get(), static_cast<short>(POLLIN | (host_.outbound.empty() ? 0 : POLLOUT)), 0};
            const MonotonicUs now = monotonic_now_us();
            MonotonicUs wake = now + options_.fault_poll_us;
            if (const MonotonicUs poll = next_poll_us(); poll != 0) wake = std::min(wake, poll);
            const MonotonicUs wait_us = wake > now ? wake - now : 0;
            const timespec timeout{static_cast<time_t>(wait_us / 1'000'000U),
                                   static_cast<long>((wait_us % 1'000'000U) * 1000U)};
            const int r = ::ppoll(fds.data(), fds.size(), &timeout, nullptr);
            if (r < 0 && errno != EINTR) return;  // cannot happen with valid fds; never spin
            if (r <= 0) continue;
            if (fds[0].revents != 0) return;
            if (fds[2].revents != 0 && device_.fd) on_readable(device_);
            if (fds[3].revents != 0 && host_.fd) on_readable(host_);
            if ((fds[1].revents & POLLIN) != 0) accept_one();
        }
    }

    World& world_;
    VirtualHidLinkOptions options_;
    SimListener listener_;
    UniqueFd stop_;
    std::thread thread_;
    MonotonicUs epoch_us_ = 0;

    End device_;
    End host_;
    bool configured_ = false;
    ps::HidConfig config_;
    std::uint32_t generation_ = 1;
    bool seen_unplugged_ = false;
    std::uint32_t seen_plug_serial_ = 0;

    std::atomic<bool> device_attached_{false};
    std::atomic<bool> host_attached_{false};
    mutable std::mutex mutex_;
    VirtualHidLinkStats stats_;
};

VirtualHidLink::VirtualHidLink(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
VirtualHidLink::~VirtualHidLink() = default;

drivers::Expected<std::unique_ptr<VirtualHidLink>> VirtualHidLink::start(
    World& world, const VirtualHidLinkOptions& options) {
    const std::string what = "virtual HID link";
    if (options.socket_path.empty())
        return Status(StatusCode::kInvalidArgument, what + ": no socket path given");
    if (options.host_queue_reports < 1 || options.host_queue_reports > 64)
        return Status(StatusCode::kInvalidArgument, what + " " + options.socket_path + ": host queue of " +
                                                        std::to_string(options.host_queue_reports) +
                                                        " reports, must be 1..64");
    if (options.device_out_queue_reports < 1 || options.device_out_queue_reports > 64)
        return Status(StatusCode::kInvalidArgument,
                      what + " " + options.socket_path + ": device OUT queue of " +
                          std::to_string(options.device_out_queue_reports) + " reports, must be 1..64");
    if (options.interval_us > 1'000'000U || options.fault_poll_us < 100 || options.fault_poll_us > 1'000'000U)
        return Status(StatusCode::kInvalidArgument,
                      what + " " + options.socket_path +
                          ": interval_us must be 0..1000000, fault_poll_us 100..1000000");
    auto listener = SimListener::listen(options.socket_path, ps::SimService::kHid);
    if (!listener) return listener.status();
    UniqueFd stop(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK));
    if (!stop) return Status::from_errno(errno, what + ": eventfd");
    auto impl = std::make_unique<Impl>(world, options, std::move(*listener), std::move(stop));
    impl->run_in_thread();
    return std::unique_ptr<VirtualHidLink>(new VirtualHidLink(std::move(impl)));
}

std::vector<std::pair<std::string, std::string>> VirtualHidLink::endpoints() const {
    return {{"hid", impl_->path()}};
}
VirtualHidLinkStats VirtualHidLink::stats() const { return impl_->stats(); }
bool VirtualHidLink::device_attached() const noexcept { return impl_->device_attached(); }
bool VirtualHidLink::host_attached() const noexcept { return impl_->host_attached(); }

}  // namespace emask::sim
