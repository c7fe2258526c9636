// The virtual GPIO chip: one server thread with one poll loop over the
// listening socket, every client connection, a stop eventfd and an inbox
// eventfd that the world listener signals when a line level changes.
#include "emask/sim/virtual_gpio.hpp"

#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <mutex>
#include <optional>
#include <thread>
#include <variant>

#include "emask/drivers/clock.hpp"
#include "emask/drivers/sim_socket.hpp"
#include "emask/drivers/unique_fd.hpp"
#include "emask/protocol/sim/gpio_wire.hpp"
#include "emask/sim/sim_listener.hpp"

namespace emask::sim {
namespace {

namespace ps = emask::protocol::sim;
using drivers::Status;
using drivers::StatusCode;
using drivers::UniqueFd;

constexpr std::uint32_t kMaxSpareLines = 64 - kSimLineCount;
constexpr std::string_view kChipName = "simgpio0";
// A client that does not read its replies for this long is dropped: the
// server thread must not stall for one client.
constexpr int kReplySendTimeoutMs = 50;
// At most this many records from one client per poll round, so a flooding
// client cannot starve the others (or the world's edges).
constexpr int kRecordsPerRound = 64;

struct WorldChange {
    SimLine line = SimLine::kEstop;
    bool level = false;
    MonotonicUs t_us = 0;
};

// World changes, pushed by GpioWorld's listener on whichever thread set the
// level, drained by the server thread. Shared with the listener, which the
// world keeps after the VirtualGpio is gone: `closed` then makes it inert.
struct Inbox {
    static constexpr std::size_t kCapacity = 1024;
    std::mutex mutex;
    bool closed = false;
    std::array<WorldChange, kCapacity> ring{};
    std::size_t head = 0;  // oldest
    std::size_t size = 0;
    std::uint64_t overflows = 0;
    UniqueFd wake;  // eventfd: readable while changes wait

    void push(const WorldChange& c) {
        std::lock_guard lock(mutex);
        if (closed) return;
        if (size == kCapacity) {  // keep the newest: the level that matters is the latest
            head = (head + 1) % kCapacity;
            --size;
            ++overflows;
        }
        ring[(head + size) % kCapacity] = c;
        ++size;
        const std::uint64_t one = 1;
        (void)!::write(wake.get(), &one, sizeof(one));
    }
};

struct Line {
    std::string name;                   // empty for a spare line
    std::optional<SimLine> world_line;  // none for a spare line
    bool external_input = false;        // driven by a switch on the sim board (e-stop, start button)
    bool spare_level = false;           // a spare line's driven level

    // The request, while handle != 0.
    std::uint32_t handle = 0;
    std::uint64_t owner = 0;  // connection id
    std::string consumer;
    bool output = false;
    bool edge_events = false;
    bool active_low = false;
    ps::GpioWireBias bias = ps::GpioWireBias::kAsIs;
    bool reported_level = false;  // edge events: the level the holder last heard of
    std::uint32_t sequence = 0;
};

struct Connection {
    std::uint64_t id = 0;
    UniqueFd fd;
    bool drop = false;
};

template <std::size_t N>
std::span<const std::uint8_t> span_of(const std::array<std::uint8_t, N>& a) {
    return {a.data(), a.size()};
}

}  // namespace

struct VirtualGpio::Impl {
    Impl(World& w, VirtualGpioOptions o, SimListener l)
        : world(w), options(std::move(o)), listener(std::move(l)) {}

    World& world;
    VirtualGpioOptions options;
    SimListener listener;
    std::shared_ptr<Inbox> inbox = std::make_shared<Inbox>();
    UniqueFd stop_fd;
    std::thread thread;

    // Server-thread state.
    std::vector<Line> lines;
    std::vector<Connection> connections;
    std::uint32_t next_handle = 1;
    std::uint64_t next_connection_id = 1;
    std::array<WorldChange, Inbox::kCapacity> drained{};

    mutable std::mutex stats_mutex;
    VirtualGpioStats stats_;

    template <typename F>
    void count(F f) {
        std::lock_guard lock(stats_mutex);
        f(stats_);
    }

    void run();
    void accept_one();
    void serve(Connection& c);
    bool handle(Connection& c, std::span<const std::uint8_t> record);
    void drain_inbox();
    void drop(Connection& c);
    void release(Line& line);
    void drive(Line& line, bool level);
    bool level_of(const Line& line) const;
    Connection* find_connection(std::uint64_t id);
    Line* find_request(std::uint16_t offset, std::uint32_t handle);

    template <std::size_t N>
    bool reply(Connection& c, const std::array<std::uint8_t, N>& bytes) {
        if (drivers::send_sim_record(c.fd.get(), span_of(bytes), kReplySendTimeoutMs)) return true;
        c.drop = true;
        return false;
    }

    ps::GpioLineReply request_line(Connection& c, const ps::GpioLineRequest& m);
};

namespace {

std::string where(const VirtualGpioOptions& o) { return "simgpio socket " + o.socket_path; }

}  // namespace

drivers::Expected<std::unique_ptr<VirtualGpio>> VirtualGpio::start(World& world,
                                                                   const VirtualGpioOptions& options) {
    if (options.spare_lines > kMaxSpareLines)
        return Status(StatusCode::kInvalidArgument,
                      where(options) + ": spare_lines = " + std::to_string(options.spare_lines) +
                          ", at most " + std::to_string(kMaxSpareLines));
    if (options.label.empty() || options.label.size() > ps::kGpioTextMax)
        return Status(StatusCode::kInvalidArgument, where(options) + ": label '" + options.label +
                                                        "' must be 1.." + std::to_string(ps::kGpioTextMax) +
                                                        " bytes");
    if (options.max_connections == 0)
        return Status(StatusCode::kInvalidArgument, where(options) + ": max_connections must be at least 1");
    auto listener = SimListener::listen(options.socket_path, ps::SimService::kGpio);
    if (!listener) return listener.status();

    auto impl = std::make_unique<Impl>(world, options, std::move(*listener));
    impl->stop_fd = UniqueFd(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK));
    impl->inbox->wake = UniqueFd(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK));
    if (!impl->stop_fd || !impl->inbox->wake) return Status::from_errno(errno, where(options) + ": eventfd");

    for (SimLine l : kAllSimLines) {
        Line line;
        line.name = line_name(l);
        line.world_line = l;
        line.external_input = is_firmware_input(l);
        impl->lines.push_back(std::move(line));
    }
    impl->lines.resize(kSimLineCount + options.spare_lines);

    // The world keeps this listener for its whole life; it holds only the
    // inbox, which is closed when the VirtualGpio stops.
    world.gpio.add_listener([inbox = impl->inbox](SimLine line, bool level, MonotonicUs t_us) {
        inbox->push(WorldChange{line, level, t_us});
    });
    Impl* raw = impl.get();
    impl->thread = std::thread([raw] { raw->run(); });
    return std::unique_ptr<VirtualGpio>(new VirtualGpio(std::move(impl)));
}

VirtualGpio::VirtualGpio(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

VirtualGpio::~VirtualGpio() {
    const std::uint64_t one = 1;
    (void)!::write(impl_->stop_fd.get(), &one, sizeof(one));
    if (impl_->thread.joinable()) impl_->thread.join();
    {
        std::lock_guard lock(impl_->inbox->mutex);
        impl_->inbox->closed = true;
    }
    // The chip powers off: every request ends, outputs fall low.
    for (Connection& c : impl_->connections) impl_->drop(c);
    impl_->connections.clear();
}

std::vector<std::pair<std::string, std::string>> VirtualGpio::endpoints() const {
    return {{"gpio", impl_->options.socket_path}};
}

VirtualGpioStats VirtualGpio::stats() const {
    VirtualGpioStats s;
    {
        std::lock_guard lock(impl_->stats_mutex);
        s = impl_->stats_;
    }
    std::lock_guard lock(impl_->inbox->mutex);
    s.inbox_overflows = impl_->inbox->overflows;
    return s;
}

// ---- The server thread ------------------------------------------------------------

void VirtualGpio::Impl::run() {
    std::vector<pollfd> fds;
    for (;;) {
        fds.clear();
        fds.push_back({stop_fd.get(), POLLIN, 0});
        fds.push_back({inbox->wake.get(), POLLIN, 0});
        fds.push_back({listener.fd(), POLLIN, 0});
        for (const Connection& c : connections) fds.push_back({c.fd.get(), POLLIN, 0});
        const int rc = ::poll(fds.data(), fds.size(), -1);
        if (rc < 0) {
            if (errno == EINTR) continue;
            return;  // cannot happen with valid fds; the destructor still cleans up
        }
        if (fds[0].revents != 0) return;
        // World changes first: an edge is stamped by the world, but its
        // delivery latency is ours.
        if (fds[1].revents != 0) drain_inbox();
        // Connections before the listener: the accept below may append to
        // `connections`, which the fds after index 3 mirror.
        for (std::size_t i = 0; i < connections.size(); ++i) {
            const short ev = fds[3 + i].revents;
            if (ev == 0) continue;
            if ((ev & POLLIN) != 0)
                serve(connections[i]);
            else
                connections[i].drop = true;  // POLLHUP / POLLERR without data: gone
        }
        for (Connection& c : connections)
            if (c.drop) drop(c);
        std::erase_if(connections, [](const Connection& c) { return !c.fd; });
        if (fds[2].revents != 0) accept_one();
    }
}

void VirtualGpio::Impl::accept_one() {
    auto peer = listener.accept(
        [this](ps::SimRole role, std::string& why) {
            if (role != ps::SimRole::kPeer) {
                why = std::string("simgpio serves role 'peer', not '") + ps::to_string(role) + "'";
                return ps::WelcomeStatus::kRefused;
            }
            if (connections.size() >= options.max_connections) {
                why = "too many connections (at most " + std::to_string(options.max_connections) + ")";
                return ps::WelcomeStatus::kRefused;
            }
            return ps::WelcomeStatus::kOk;
        },
        options.hello_timeout_ms);
    if (!peer) {
        if (peer.status().code() != StatusCode::kTimeout) count([](VirtualGpioStats& s) { ++s.refused; });
        return;
    }
    connections.push_back(Connection{next_connection_id++, std::move(peer->fd), false});
    count([](VirtualGpioStats& s) { ++s.connections; });
}

void VirtualGpio::Impl::serve(Connection& c) {
    std::array<std::uint8_t, ps::kGpioMaxRecordBytes> buf{};
    for (int i = 0; i < kRecordsPerRound && !c.drop; ++i) {
        auto n = drivers::receive_sim_record(c.fd.get(), buf, 0);
        if (!n) {
            if (n.status().code() == StatusCode::kTimeout) return;  // drained
            if (n.status().code() == StatusCode::kProtocol)         // a record longer than any simgpio record
                count([](VirtualGpioStats& s) { ++s.malformed; });
            c.drop = true;
            return;
        }
        if (!handle(c, std::span<const std::uint8_t>(buf.data(), *n))) {
            count([](VirtualGpioStats& s) { ++s.malformed; });
            c.drop = true;
        }
    }
}

// Returns false when the record is malformed or not one a client may send:
// such a client is not speaking simgpio and is disconnected.
bool VirtualGpio::Impl::handle(Connection& c, std::span<const std::uint8_t> record) {
    auto msg = ps::decode_gpio_message(record);
    if (!msg) return false;
    const auto count_lines = static_cast<std::uint32_t>(lines.size());
    if (const auto* m = std::get_if<ps::GpioChipInfoRequest>(&*msg)) {
        reply(c, ps::encode_gpio(ps::GpioChipInfoReply{m->request_id, std::string(kChipName), options.label,
                                                       count_lines}));
        return true;
    }
    if (const auto* m = std::get_if<ps::GpioLineInfoRequest>(&*msg)) {
        ps::GpioLineInfoReply r;
        r.request_id = m->request_id;
        r.offset = m->offset;
        if (m->offset >= count_lines) {
            r.status = ps::GpioStatus::kNotFound;
        } else {
            const Line& l = lines[m->offset];
            r.name = l.name;
            r.used = l.handle != 0;
            if (r.used) {
                r.output = l.output;
                r.active_low = l.active_low;
                r.edge_events = l.edge_events;
                r.bias = l.bias;
                r.consumer = l.consumer;
            }
        }
        reply(c, ps::encode_gpio(r));
        return true;
    }
    if (const auto* m = std::get_if<ps::GpioLineRequest>(&*msg)) {
        reply(c, ps::encode_gpio(request_line(c, *m)));
        return true;
    }
    if (const auto* m = std::get_if<ps::GpioSetValue>(&*msg)) {
        ps::GpioValueReply r{ps::GpioMessageType::kSetReply, m->request_id, m->offset, ps::GpioStatus::kOk,
                             false};
        Line* l = find_request(m->offset, m->handle);
        if (l == nullptr || !l->output) {
            r.status = ps::GpioStatus::kInvalid;
        } else {
            drive(*l, m->level_high);
            r.level_high = level_of(*l);
        }
        reply(c, ps::encode_gpio(r));
        return true;
    }
    if (const auto* m = std::get_if<ps::GpioGetValue>(&*msg)) {
        ps::GpioValueReply r{ps::GpioMessageType::kGetReply, m->request_id, m->offset, ps::GpioStatus::kOk,
                             false};
        if (const Line* l = find_request(m->offset, m->handle))
            r.level_high = level_of(*l);
        else
            r.status = ps::GpioStatus::kInvalid;
        reply(c, ps::encode_gpio(r));
        return true;
    }
    if (const auto* m = std::get_if<ps::GpioRelease>(&*msg)) {
        ps::GpioValueReply r{ps::GpioMessageType::kReleaseReply, m->request_id, m->offset,
                             ps::GpioStatus::kOk, false};
        if (Line* l = find_request(m->offset, m->handle))
            release(*l);
        else
            r.status = ps::GpioStatus::kInvalid;
        reply(c, ps::encode_gpio(r));
        return true;
    }
    return false;  // a reply or an event: only the simulator sends those
}

ps::GpioLineReply VirtualGpio::Impl::request_line(Connection& c, const ps::GpioLineRequest& m) {
    // Edges the world produced before this request must not be reported as
    // if they came after it.
    drain_inbox();
    ps::GpioLineReply r;
    r.request_id = m.request_id;
    std::size_t offset = lines.size();
    if (m.offset == ps::kGpioOffsetByName) {
        for (std::size_t i = 0; i < lines.size(); ++i)
            if (!lines[i].name.empty() && lines[i].name == m.name) offset = i;
        if (offset == lines.size()) {
            r.status = ps::GpioStatus::kNotFound;
            r.text = "no line named '" + m.name + "'";
            return r;
        }
    } else if (m.offset < lines.size()) {
        offset = m.offset;
    } else {
        r.status = ps::GpioStatus::kNotFound;
        r.text = "no line " + std::to_string(m.offset) + " (" + std::to_string(lines.size()) + " lines)";
        return r;
    }
    r.offset = static_cast<std::uint16_t>(offset);
    Line& l = lines[offset];
    r.level_high = level_of(l);
    if (l.handle != 0) {
        r.status = ps::GpioStatus::kBusy;
        r.text = l.consumer;
        return r;
    }
    if (m.output && m.edge_events) {
        r.status = ps::GpioStatus::kInvalid;
        r.text = "edge events need an input";
        return r;
    }
    if (m.output && l.external_input) {
        // A real chip would drive the pin against the switch; the sim board
        // refuses, since a firmware doing that has its board file wrong.
        r.status = ps::GpioStatus::kInvalid;
        r.text = l.name + " is wired to a switch: it can only be an input";
        return r;
    }
    l.handle = next_handle++;
    if (next_handle == 0) next_handle = 1;
    l.owner = c.id;
    l.consumer = m.consumer;
    l.output = m.output;
    l.edge_events = m.edge_events;
    l.active_low = m.active_low;
    l.bias = m.bias;
    l.sequence = 0;
    if (l.output) drive(l, m.initial_high);
    r.level_high = level_of(l);
    l.reported_level = r.level_high;
    r.handle = l.handle;
    count([](VirtualGpioStats& s) { ++s.requests; });
    return r;
}

void VirtualGpio::Impl::drain_inbox() {
    std::size_t n = 0;
    {
        std::lock_guard lock(inbox->mutex);
        std::uint64_t counter = 0;
        (void)!::read(inbox->wake.get(), &counter, sizeof(counter));
        for (; n < inbox->size; ++n) drained[n] = inbox->ring[(inbox->head + n) % Inbox::kCapacity];
        inbox->head = 0;
        inbox->size = 0;
    }
    std::uint64_t sent = 0;
    std::uint64_t dropped = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const WorldChange& w = drained[i];
        Line& l = lines[static_cast<std::size_t>(w.line)];
        // Only a changed level is an edge: the level in the request reply
        // may already include this change.
        if (l.handle == 0 || !l.edge_events || l.reported_level == w.level) continue;
        l.reported_level = w.level;
        Connection* c = find_connection(l.owner);
        if (c == nullptr || c->drop) continue;
        const ps::GpioEdgeEvent ev{++l.sequence, static_cast<std::uint16_t>(w.line),
                                   w.level ? ps::GpioWireEdge::kRising : ps::GpioWireEdge::kFalling, w.t_us};
        // Never wait: a client that does not read loses events, as a full
        // kernel FIFO does (the sequence number shows the gap).
        const Status s = drivers::send_sim_record(c->fd.get(), span_of(ps::encode_gpio(ev)), 0);
        if (s)
            ++sent;
        else if (s.code() == StatusCode::kTimeout)
            ++dropped;
        else
            c->drop = true;
    }
    if (sent != 0 || dropped != 0)
        count([&](VirtualGpioStats& s) {
            s.events_sent += sent;
            s.events_dropped += dropped;
        });
}

void VirtualGpio::Impl::drop(Connection& c) {
    for (Line& l : lines)
        if (l.handle != 0 && l.owner == c.id) release(l);
    c.fd.reset();
}

void VirtualGpio::Impl::release(Line& line) {
    // The sim board's outputs have pull-downs: a released output falls low.
    if (line.output) drive(line, false);
    line.handle = 0;
    line.owner = 0;
    line.consumer.clear();
    line.output = false;
    line.edge_events = false;
    line.active_low = false;
    line.bias = ps::GpioWireBias::kAsIs;
}

void VirtualGpio::Impl::drive(Line& line, bool level) {
    if (line.world_line)
        world.gpio.set_level(*line.world_line, level, drivers::monotonic_now_us());
    else
        line.spare_level = level;
}

bool VirtualGpio::Impl::level_of(const Line& line) const {
    if (line.world_line) return world.gpio.level(*line.world_line);
    if (line.handle != 0 && line.output) return line.spare_level;
    return line.handle != 0 && line.bias == ps::GpioWireBias::kPullUp;  // an unwired input reads its bias
}

Connection* VirtualGpio::Impl::find_connection(std::uint64_t id) {
    for (Connection& c : connections)
        if (c.id == id) return &c;
    return nullptr;
}

Line* VirtualGpio::Impl::find_request(std::uint16_t offset, std::uint32_t handle) {
    if (handle == 0 || offset >= lines.size() || lines[offset].handle != handle) return nullptr;
    return &lines[offset];
}

}  // namespace emask::sim
