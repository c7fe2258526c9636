// The simcan bus hub; behaviour and wire format in docs/sim/can.md.
//
// Two threads: the accept thread runs the Hello/Welcome handshake (which may
// wait for a slow client) so that it never holds up the bus; the bus thread
// owns every connection, the frame queue and the in-process nodes, so none
// of them needs a lock. Accepted connections reach the bus thread through a
// short mutex-guarded hand-over list and an eventfd.
#include "emask/sim/can_hub.hpp"

#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <time.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <random>
#include <thread>

#include "emask/drivers/can_frame_text.hpp"
#include "emask/drivers/sim_socket.hpp"
#include "emask/drivers/unique_fd.hpp"
#include "emask/protocol/sim/can_wire.hpp"
#include "emask/sim/sim_listener.hpp"

namespace emask::sim {
namespace {

namespace ps = emask::protocol::sim;
using drivers::monotonic_now_us;
using drivers::MonotonicUs;
using drivers::Status;
using drivers::StatusCode;
using drivers::UniqueFd;

constexpr MonotonicUs kTickPeriodUs = 1000;  // CanNode: tick() at least every 1 ms
constexpr int kRecordsPerPeerPerRound = 32;  // fairness: one flooding peer cannot starve the rest
constexpr int kHandshakeTimeoutMs =
    2000;  // a client has this long to send its Hello (the accept thread waits, not the bus)

void signal_eventfd(int fd) noexcept {
    const std::uint64_t one = 1;
    while (::write(fd, &one, sizeof one) < 0 && errno == EINTR) {
    }
}

void drain_eventfd(int fd) noexcept {
    std::uint64_t value = 0;
    while (::read(fd, &value, sizeof value) < 0 && errno == EINTR) {
    }
}

}  // namespace

struct CanHub::Impl {
    struct Peer {
        UniqueFd fd;
        std::uint64_t id = 0;
        std::uint32_t rx_dropped = 0;  // reported to the peer in every record
        bool dead = false;
        std::string why;  // set when dead: why we let it go
    };
    struct Pending {
        CanFrame frame{};
        std::uint64_t sender = 0;  // peer or node id
        MonotonicUs due_us = 0;    // bus time: when it is on the bus
        bool lost = false;         // can.drop decided: reaches nobody but its sender's echo
    };
    struct NodeSlot {
        std::shared_ptr<CanNode> node;
        std::uint64_t id = 0;
    };

    Impl(World& w, CanHubOptions o, SimListener l)
        : world(w), options(std::move(o)), listener(std::move(l)), rng(w.derive_seed("can")) {}

    World& world;
    CanHubOptions options;
    SimListener listener;
    std::mt19937_64 rng;
    UniqueFd stop_fd;  // the accept thread's stop signal
    UniqueFd wake_fd;  // the bus thread: stop, or new peers waiting
    std::atomic<bool> stopping{false};
    std::FILE* log = nullptr;

    std::thread accept_thread;
    std::thread bus_thread;

    std::mutex handover_mutex;
    std::vector<UniqueFd> handover;  // accepted, welcomed, not yet on the bus

    // Owned by the bus thread (and by start() before it runs).
    std::vector<Peer> peers;
    std::vector<NodeSlot> nodes;
    std::vector<pollfd> pollfds;
    std::vector<Pending> queue;  // ring of queue_capacity
    std::size_t queue_head = 0;
    std::size_t queue_size = 0;
    MonotonicUs last_due_us = 0;  // keeps order when can.delay shrinks
    std::uint64_t next_id = 1;

    // Readable from any thread.
    std::atomic<std::uint64_t> frames_sent{0}, frames_lost{0}, frames_delivered{0}, rx_overflows{0},
        queue_overflows{0}, peers_accepted{0}, peers_garbage{0}, peers_connected{0};
    mutable std::mutex reason_mutex;
    std::string last_garbage_reason;

    // One line on stderr: "emask-sim: simcan PATH: WHAT: DETAIL".
    void log_line(const char* what, const std::string& detail) const {
        std::fprintf(stderr, "emask-sim: simcan %s: %s%s%s\n", options.path.c_str(), what,
                     what[0] != '\0' ? ": " : "", detail.c_str());
    }

    // ---- accept thread ----------------------------------------------------

    void accept_loop() {
        std::array<pollfd, 2> fds{pollfd{listener.fd(), POLLIN, 0}, pollfd{stop_fd.get(), POLLIN, 0}};
        while (!stopping.load()) {
            if (::poll(fds.data(), fds.size(), -1) < 0 && errno != EINTR) {
                log_line("accept poll failed", std::strerror(errno));
                return;
            }
            if (stopping.load()) return;
            if ((fds[0].revents & POLLIN) == 0) continue;
            auto peer = listener.accept(
                [this](ps::SimRole role, std::string& why) {
                    if (role != ps::SimRole::kPeer) {
                        why = std::string("a CAN bus has only peers, not a ") + ps::to_string(role);
                        return ps::WelcomeStatus::kRefused;
                    }
                    if (peers_connected.load() >= options.max_peers) {
                        why = "the bus already has " + std::to_string(options.max_peers) +
                              " participants (CanHubOptions::max_peers)";
                        return ps::WelcomeStatus::kRefused;
                    }
                    return ps::WelcomeStatus::kOk;
                },
                kHandshakeTimeoutMs);
            if (!peer) {
                if (peer.status().code() != StatusCode::kTimeout) log_line("", peer.status().message());
                continue;
            }
            if (options.peer_send_buffer_bytes > 0)
                (void)::setsockopt(peer->fd.get(), SOL_SOCKET, SO_SNDBUF, &options.peer_send_buffer_bytes,
                                   sizeof options.peer_send_buffer_bytes);
            {
                std::lock_guard<std::mutex> lock(handover_mutex);
                handover.push_back(std::move(peer->fd));
            }
            // Counted here, so that the max_peers check sees it at once.
            peers_connected.fetch_add(1);
            peers_accepted.fetch_add(1);
            signal_eventfd(wake_fd.get());
        }
    }

    // ---- bus thread ------------------------------------------------------------

    void adopt_peers() {
        std::vector<UniqueFd> fresh;
        {
            std::lock_guard<std::mutex> lock(handover_mutex);
            fresh.swap(handover);
        }
        for (UniqueFd& fd : fresh) {
            Peer p;
            p.fd = std::move(fd);
            p.id = next_id++;
            peers.push_back(std::move(p));
        }
    }

    // Takes a frame onto the bus queue. Called for peers' records and for
    // nodes' CanSend, both on the bus thread (or in start(), before it runs).
    void submit(const CanFrame& frame, std::uint64_t sender) {
        frames_sent.fetch_add(1);
        if (queue_size == queue.size()) {
            queue_overflows.fetch_add(1);
            return;
        }
        const double drop_pct = world.faults.can_drop_pct.load();
        const std::uint32_t delay_ms = world.faults.can_delay_ms.load();
        Pending p;
        p.frame = frame;
        p.sender = sender;
        // One draw per frame, taken in bus order: repeatable for a given seed.
        p.lost = drop_pct > 0.0 && std::uniform_real_distribution<double>(0.0, 100.0)(rng) < drop_pct;
        p.due_us = std::max(monotonic_now_us() + static_cast<MonotonicUs>(delay_ms) * 1000, last_due_us);
        last_due_us = p.due_us;
        if (p.lost) frames_lost.fetch_add(1);
        queue[(queue_head + queue_size) % queue.size()] = p;
        ++queue_size;
    }

    void submit_from_node(const CanFrame& frame, std::uint64_t node_id) {
        if (Status s = drivers::validate_can_frame(frame); !s) {
            log_line("an in-process node sent an invalid frame, ignored", s.message());
            return;
        }
        submit(frame, node_id);
    }

    void drop_peer(Peer& peer, std::string why, bool garbage) {
        if (peer.dead) return;
        peer.dead = true;
        peer.why = std::move(why);
        if (garbage) {
            peers_garbage.fetch_add(1);
            log_line("disconnected a participant that sent garbage", peer.why);
            std::lock_guard<std::mutex> lock(reason_mutex);
            last_garbage_reason = peer.why;
        }
    }

    void read_peer(Peer& peer) {
        std::array<std::uint8_t, 64> buf{};
        for (int i = 0; i < kRecordsPerPeerPerRound && !peer.dead; ++i) {
            auto n = drivers::receive_sim_record(peer.fd.get(), buf, 0);
            if (!n) {
                const StatusCode code = n.status().code();
                if (code == StatusCode::kTimeout) return;  // drained
                if (code == StatusCode::kDisconnected) {
                    drop_peer(peer, "closed the connection", false);
                } else if (code == StatusCode::kProtocol) {
                    drop_peer(peer, n.status().message() + " (a CAN record is 32 bytes)", true);
                } else {
                    drop_peer(peer, n.status().message(), false);
                }
                return;
            }
            auto record = ps::decode_can_record(std::span<const std::uint8_t>(buf.data(), *n));
            if (!record) {
                drop_peer(
                    peer,
                    "malformed CAN record of " + std::to_string(*n) + " bytes: " + record.error().message(),
                    true);
                return;
            }
            if (record->timestamp_us != 0 || record->flags != 0 || record->rx_dropped != 0) {
                drop_peer(peer,
                          "CAN record with timestamp_us, flags or rx_dropped set: a participant must "
                          "write 0 there (the hub fills them in)",
                          true);
                return;
            }
            submit(record->frame, peer.id);
        }
    }

    void send_to_peer(Peer& peer, const Pending& p, bool own) {
        ps::CanRecord r;
        r.frame = p.frame;
        r.timestamp_us = p.due_us;
        r.flags = own ? ps::can_record_flag::kOwn : 0;
        r.rx_dropped = peer.rx_dropped;
        const auto bytes = ps::encode_can_record(r);
        for (;;) {
            const ssize_t rc = ::send(peer.fd.get(), bytes.data(), bytes.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
            if (rc == static_cast<ssize_t>(bytes.size())) {
                if (!own) frames_delivered.fetch_add(1);
                return;
            }
            const int err = rc < 0 ? errno : EIO;
            if (err == EINTR) continue;
            if (err == EAGAIN || err == EWOULDBLOCK || err == ENOBUFS) {
                // Its receive queue is full: the frame is lost for it alone,
                // as a SocketCAN socket drops on rx queue overflow.
                ++peer.rx_dropped;
                rx_overflows.fetch_add(1);
                return;
            }
            drop_peer(peer, err == EPIPE || err == ECONNRESET ? "closed the connection" : std::strerror(err),
                      false);
            return;
        }
    }

    void write_log(const Pending& p) const {
        if (log == nullptr) return;
        std::fprintf(log, "(%llu.%06llu) %s %s\n", static_cast<unsigned long long>(p.due_us / 1'000'000),
                     static_cast<unsigned long long>(p.due_us % 1'000'000), options.log_interface.c_str(),
                     drivers::format_can_frame_text(p.frame).c_str());
    }

    void put_on_bus(const Pending& p) {
        for (Peer& peer : peers) {
            if (peer.dead) continue;
            if (peer.id == p.sender)
                send_to_peer(peer, p, true);
            else if (!p.lost)
                send_to_peer(peer, p, false);
        }
        if (p.lost) return;
        write_log(p);
        for (NodeSlot& slot : nodes) {
            if (slot.id == p.sender) continue;  // a node has no echo (can_node.hpp)
            slot.node->on_frame(p.frame, p.due_us);
            frames_delivered.fetch_add(1);
            slot.node->tick(monotonic_now_us());
        }
    }

    void deliver_due(MonotonicUs now) {
        // Frames nodes send from on_frame() join the queue behind these and
        // go out in the next round, so two nodes cannot recurse forever here.
        std::size_t n = queue_size;
        while (n-- > 0 && queue[queue_head].due_us <= now) {
            const Pending p = queue[queue_head];
            queue_head = (queue_head + 1) % queue.size();
            --queue_size;
            put_on_bus(p);
        }
    }

    void sweep_dead_peers() {
        const auto gone = std::remove_if(peers.begin(), peers.end(), [](const Peer& p) { return p.dead; });
        const auto removed = static_cast<std::uint64_t>(peers.end() - gone);
        if (removed == 0) return;
        peers.erase(gone, peers.end());
        peers_connected.fetch_sub(removed);
    }

    void bus_loop() {
        MonotonicUs next_tick_us = monotonic_now_us();
        while (!stopping.load()) {
            MonotonicUs now = monotonic_now_us();
            if (now >= next_tick_us) {
                for (NodeSlot& slot : nodes) slot.node->tick(now);
                next_tick_us = now + kTickPeriodUs;
            }
            deliver_due(now);
            sweep_dead_peers();

            MonotonicUs wake_us = next_tick_us;
            if (queue_size > 0) wake_us = std::min(wake_us, queue[queue_head].due_us);
            now = monotonic_now_us();
            const MonotonicUs wait_us = wake_us > now ? wake_us - now : 0;
            pollfds.clear();
            pollfds.push_back(pollfd{wake_fd.get(), POLLIN, 0});
            for (const Peer& p : peers) pollfds.push_back(pollfd{p.fd.get(), POLLIN, 0});
            timespec ts{static_cast<time_t>(wait_us / 1'000'000),
                        static_cast<long>(wait_us % 1'000'000) * 1000};
            if (::ppoll(pollfds.data(), pollfds.size(), &ts, nullptr) < 0 && errno != EINTR) {
                log_line("bus poll failed", std::strerror(errno));
                return;
            }
            if (pollfds[0].revents & POLLIN) {
                drain_eventfd(wake_fd.get());
                if (stopping.load()) return;
            }
            // Read in connection order; peers adopted below are polled next round.
            const std::size_t polled = pollfds.size() - 1;
            for (std::size_t i = 0; i < polled; ++i)
                if (pollfds[i + 1].revents != 0) read_peer(peers[i]);
            adopt_peers();
        }
    }
};

CanHub::CanHub(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

drivers::Expected<std::unique_ptr<CanHub>> CanHub::start(World& world, const CanHubOptions& options,
                                                         std::vector<std::shared_ptr<CanNode>> nodes) {
    const std::string what = "simcan bus " + options.path;
    if (options.path.empty())
        return Status(StatusCode::kInvalidArgument, "simcan bus: CanHubOptions::path is empty");
    if (options.queue_capacity == 0)
        return Status(StatusCode::kInvalidArgument,
                      what + ": CanHubOptions::queue_capacity must be at least 1");
    for (const auto& node : nodes)
        if (!node) return Status(StatusCode::kInvalidArgument, what + ": a null CanNode was attached");

    auto listener = SimListener::listen(options.path, ps::SimService::kCan);
    if (!listener) return listener.status();
    auto impl = std::make_unique<Impl>(world, options, std::move(*listener));
    impl->stop_fd.reset(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK));
    impl->wake_fd.reset(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK));
    if (!impl->stop_fd || !impl->wake_fd) return Status::from_errno(errno, what + ": eventfd");
    if (!options.log_path.empty()) {
        impl->log = std::fopen(options.log_path.c_str(), "w");
        if (impl->log == nullptr)
            return Status::from_errno(errno, what + ": cannot write the CAN log " + options.log_path);
        std::setvbuf(impl->log, nullptr, _IOLBF, 0);  // whole lines, readable while the bus runs
    }
    impl->queue.resize(options.queue_capacity);
    impl->peers.reserve(options.max_peers);
    impl->pollfds.reserve(options.max_peers + 1);

    Impl* raw = impl.get();
    for (auto& node : nodes) {
        const std::uint64_t id = raw->next_id++;
        raw->nodes.push_back(Impl::NodeSlot{node, id});
        node->attach([raw, id](const CanFrame& frame) { raw->submit_from_node(frame, id); });
    }
    raw->bus_thread = std::thread([raw] { raw->bus_loop(); });
    raw->accept_thread = std::thread([raw] { raw->accept_loop(); });
    return std::unique_ptr<CanHub>(new CanHub(std::move(impl)));
}

CanHub::~CanHub() {
    impl_->stopping.store(true);
    signal_eventfd(impl_->stop_fd.get());
    signal_eventfd(impl_->wake_fd.get());
    if (impl_->accept_thread.joinable()) impl_->accept_thread.join();
    if (impl_->bus_thread.joinable()) impl_->bus_thread.join();
    if (impl_->log != nullptr) std::fclose(impl_->log);
    // Peers close with impl_ (they read end-of-file); ~SimListener unlinks the socket.
}

std::vector<std::pair<std::string, std::string>> CanHub::endpoints() const {
    std::vector<std::pair<std::string, std::string>> out{{"can", impl_->options.path}};
    if (!impl_->options.log_path.empty()) out.emplace_back("can-log", impl_->options.log_path);
    return out;
}

CanHubStats CanHub::stats() const noexcept {
    CanHubStats s;
    s.frames_sent = impl_->frames_sent.load();
    s.frames_lost = impl_->frames_lost.load();
    s.frames_delivered = impl_->frames_delivered.load();
    s.rx_overflows = impl_->rx_overflows.load();
    s.queue_overflows = impl_->queue_overflows.load();
    s.peers_accepted = impl_->peers_accepted.load();
    s.peers_dropped_for_garbage = impl_->peers_garbage.load();
    s.peers_connected = impl_->peers_connected.load();
    return s;
}

std::string CanHub::last_garbage_reason() const {
    std::lock_guard<std::mutex> lock(impl_->reason_mutex);
    return impl_->last_garbage_reason;
}

}  // namespace emask::sim
