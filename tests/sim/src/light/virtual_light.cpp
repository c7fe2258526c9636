// The virtual light controller's transports (docs/sim/light.md §2):
//
//   firmware --(opens)--> pty B slave            pty A slave <--(opens)-- libmodbus RTU server
//                         pty B master <-relay-> pty A master
//
// libmodbus itself frames, CRC-checks and answers the RTU bytes on pty A;
// the relay thread copies bytes between the two masters and is the one place
// where the byte stream is damaged on purpose (modbus.crc_errors flips a CRC
// byte of a reply frame, modbus.timeout swallows requests). TCP clients are
// served by the server thread with their own sockets (poll + modbus_set_socket,
// since modbus_tcp_accept would overwrite the context's socket).
#include <arpa/inet.h>
#include <fcntl.h>
#include <modbus.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <thread>

#include "emask/drivers/unique_fd.hpp"
#include "emask/protocol/modbus/requests.hpp"
#include "emask/sim/virtual_light.hpp"
#include "light_model.hpp"

namespace emask::sim {

namespace pm = protocol::modbus;
using drivers::Expected;
using drivers::Status;
using drivers::StatusCode;
using drivers::UniqueFd;

namespace {

constexpr std::size_t kRtuChecksumBytes = 2;

Status invalid(const std::string& what) { return Status(StatusCode::kInvalidArgument, "light: " + what); }

struct TableSpan {
    std::uint16_t start = 0;
    std::uint16_t count = 0;
};

// One libmodbus block per table, from the lowest to the highest field.
struct Layout {
    TableSpan coils, holding, input;
};

Layout layout_for(const pm::RegisterMap& map) {
    std::array<std::uint32_t, 4> lo{0xFFFFFFFFU, 0xFFFFFFFFU, 0xFFFFFFFFU, 0xFFFFFFFFU};
    std::array<std::uint32_t, 4> hi{};
    for (const pm::RegisterField& f : pm::register_fields(map)) {
        const auto t = static_cast<std::size_t>(f.table);
        lo[t] = std::min(lo[t], f.address);
        hi[t] = std::max(hi[t], f.address + f.width);
    }
    auto span = [&](pm::ModbusTable table) {
        const auto t = static_cast<std::size_t>(table);
        if (hi[t] == 0) return TableSpan{};
        return TableSpan{static_cast<std::uint16_t>(lo[t]), static_cast<std::uint16_t>(hi[t] - lo[t])};
    };
    return {span(pm::ModbusTable::kCoil), span(pm::ModbusTable::kHoldingRegister),
            span(pm::ModbusTable::kInputRegister)};
}

// A pty pair in raw mode (no echo, no line editing, no CR/LF mapping: Modbus
// RTU is binary). The master is non-blocking for the relay.
Status open_pty(UniqueFd& master, std::string& slave_path, const char* which) {
    master.reset(::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC | O_NONBLOCK));
    if (!master) return Status::from_errno(errno, std::string("light: posix_openpt (pty ") + which + ")");
    if (::grantpt(master.get()) != 0 || ::unlockpt(master.get()) != 0)
        return Status::from_errno(errno, std::string("light: unlockpt (pty ") + which + ")");
    std::array<char, 128> name{};
    if (::ptsname_r(master.get(), name.data(), name.size()) != 0)
        return Status::from_errno(errno, std::string("light: ptsname_r (pty ") + which + ")");
    slave_path = name.data();
    return Status::ok();
}

Status make_raw(int fd, const std::string& path) {
    termios tio{};
    if (::tcgetattr(fd, &tio) != 0) return Status::from_errno(errno, "light: tcgetattr " + path);
    ::cfmakeraw(&tio);
    if (::tcsetattr(fd, TCSANOW, &tio) != 0) return Status::from_errno(errno, "light: tcsetattr " + path);
    return Status::ok();
}

// Writes what fits; a full pty buffer (nobody reading) drops the rest, as a
// UART with nobody listening would.
void write_some(int fd, const std::uint8_t* data, std::size_t n) {
    while (n > 0) {
        const ssize_t w = ::write(fd, data, n);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) return;
        data += w;
        n -= static_cast<std::size_t>(w);
    }
}

bool is_known_function(std::uint8_t fc) noexcept {
    switch (fc) {
        case 0x01:
        case 0x02:
        case 0x03:
        case 0x04:
        case 0x05:
        case 0x06:
        case 0x0F:
        case 0x10: return true;
        default: return false;
    }
}

}  // namespace

struct VirtualLight::Impl {
    World& world;
    VirtualLightOptions opt;
    LightModel model;
    Layout layout;
    modbus_mapping_t* mapping = nullptr;

    // RTU
    UniqueFd a_master;  // relay side of the server's pty
    std::string a_slave_path;
    modbus_t* rtu_ctx = nullptr;  // connected to pty A's slave
    UniqueFd b_master;            // relay side of the firmware's pty
    UniqueFd b_keepalive;         // a pty B slave fd we hold, so its master never hangs up
    std::string b_slave_path;
    bool link_created = false;
    bool path_file_created = false;
    std::mt19937_64 rng;

    // TCP
    UniqueFd listen_fd;
    modbus_t* tcp_ctx = nullptr;  // framing only; its socket is set per request
    std::vector<UniqueFd> clients;
    std::uint16_t port = 0;

    UniqueFd stop_r, stop_w;
    std::thread server_thread, relay_thread;

    std::atomic<std::uint64_t> requests{0}, replies{0}, exceptions{0}, unanswered{0}, crc_corrupted{0},
        bad_crc_requests{0}, tcp_connections{0}, watchdog_expiries{0}, overtemp_trips{0};

    std::array<std::uint16_t, pm::kMaxWriteBits> values{};  // decoded write values

    Impl(World& w, const VirtualLightOptions& o, MonotonicUs now_us)
        : world(w),
          opt(o),
          model(o.map, o.thermal, o.firmware, now_us),
          layout(layout_for(o.map)),
          rng(w.derive_seed("light")) {}

    ~Impl() {
        if (rtu_ctx != nullptr) {
            modbus_close(rtu_ctx);
            modbus_free(rtu_ctx);
        }
        if (tcp_ctx != nullptr) modbus_free(tcp_ctx);  // never connected: owns no socket
        if (mapping != nullptr) modbus_mapping_free(mapping);
        if (link_created) ::unlink(opt.rtu_link_path.c_str());
        if (path_file_created) ::unlink(opt.rtu_path_file.c_str());
    }

    Status open_rtu();
    Status open_tcp();
    void serve();
    void relay();
    void publish();
    void refresh_mapping();
    void receive_rtu(std::uint8_t* query);
    bool receive_tcp(int fd, std::uint8_t* query);
    void handle(modbus_t* ctx, const std::uint8_t* query, int length, bool rtu);
    std::uint8_t execute(protocol::ByteSpan pdu, MonotonicUs now_us);
    void reply_exception(modbus_t* ctx, const std::uint8_t* query, std::uint8_t code);
    void advance(MonotonicUs now_us) {
        model.advance(now_us, world.gpio, world.faults.light_overtemp.load());
        watchdog_expiries = model.watchdog_expiries();
        overtemp_trips = model.overtemp_trips();
    }
};

Status VirtualLight::Impl::open_rtu() {
    if (Status s = open_pty(a_master, a_slave_path, "A, server"); !s) return s;
    if (Status s = open_pty(b_master, b_slave_path, "B, firmware"); !s) return s;
    // Raw before anyone opens it: with the default ECHO the relay would read
    // its own writes back.
    b_keepalive.reset(::open(b_slave_path.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC));
    if (!b_keepalive) return Status::from_errno(errno, "light: open " + b_slave_path);
    if (Status s = make_raw(b_keepalive.get(), b_slave_path); !s) return s;

    rtu_ctx = modbus_new_rtu(a_slave_path.c_str(), opt.baud, 'N', 8, 1);
    if (rtu_ctx == nullptr) return Status::from_errno(errno, "light: modbus_new_rtu " + a_slave_path);
    modbus_set_slave(rtu_ctx, opt.slave_id);  // an RTU server must know its own id
    if (modbus_connect(rtu_ctx) != 0)
        return Status::from_errno(errno, "light: modbus_connect " + a_slave_path);
    // Bounds a frame that stops half-way, so a stop request is never held up.
    modbus_set_indication_timeout(rtu_ctx, 0, 200'000);
    modbus_set_byte_timeout(rtu_ctx, 0, 100'000);

    if (!opt.rtu_link_path.empty()) {
        struct stat st {};
        if (::lstat(opt.rtu_link_path.c_str(), &st) == 0) {
            if (!S_ISLNK(st.st_mode))
                return Status(StatusCode::kBusy, "light: --modbus-rtu-link " + opt.rtu_link_path +
                                                     " exists and is not a symlink");
            ::unlink(opt.rtu_link_path.c_str());  // a stale link from an earlier run
        }
        if (::symlink(b_slave_path.c_str(), opt.rtu_link_path.c_str()) != 0)
            return Status::from_errno(errno, "light: symlink " + opt.rtu_link_path + " -> " + b_slave_path);
        link_created = true;
    }
    if (!opt.rtu_path_file.empty()) {
        // Written whole then renamed, so a watcher never reads half a path.
        const std::string tmp = opt.rtu_path_file + ".tmp";
        std::FILE* f = std::fopen(tmp.c_str(), "we");
        if (f == nullptr) return Status::from_errno(errno, "light: rtu_path_file " + tmp);
        const bool ok = std::fprintf(f, "%s\n", b_slave_path.c_str()) > 0;
        const bool closed = std::fclose(f) == 0;
        if (!ok || !closed || ::rename(tmp.c_str(), opt.rtu_path_file.c_str()) != 0)
            return Status::from_errno(errno, "light: rtu_path_file " + opt.rtu_path_file);
        path_file_created = true;
    }
    if (opt.print_rtu_path) {
        std::printf("light: modbus rtu slave tty %s%s%s\n", b_slave_path.c_str(),
                    opt.rtu_link_path.empty() ? "" : " link ", opt.rtu_link_path.c_str());
        std::fflush(stdout);
    }
    return Status::ok();
}

Status VirtualLight::Impl::open_tcp() {
    const std::string where = opt.tcp_host + ":" + std::to_string(opt.tcp_port);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(opt.tcp_port);
    if (::inet_pton(AF_INET, opt.tcp_host.c_str(), &addr.sin_addr) != 1)
        return invalid("tcp_host " + opt.tcp_host + " is not an IPv4 address");
    listen_fd.reset(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0));
    if (!listen_fd) return Status::from_errno(errno, "light: socket for " + where);
    const int one = 1;
    ::setsockopt(listen_fd.get(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (::bind(listen_fd.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0)
        return Status::from_errno(errno, "light: bind " + where);
    if (::listen(listen_fd.get(), 8) != 0) return Status::from_errno(errno, "light: listen " + where);
    socklen_t len = sizeof addr;
    if (::getsockname(listen_fd.get(), reinterpret_cast<sockaddr*>(&addr), &len) != 0)
        return Status::from_errno(errno, "light: getsockname " + where);
    port = ntohs(addr.sin_port);
    tcp_ctx = modbus_new_tcp(opt.tcp_host.c_str(), port);
    if (tcp_ctx == nullptr) return Status::from_errno(errno, "light: modbus_new_tcp " + where);
    modbus_set_indication_timeout(tcp_ctx, 0, 200'000);
    modbus_set_byte_timeout(tcp_ctx, 0, 100'000);
    return Status::ok();
}

void VirtualLight::Impl::publish() {
    for (const LightChannel c : pm::kAllLightChannels) world.light.set(c, model.truth(c));
}

void VirtualLight::Impl::refresh_mapping() {
    auto settings = pm::encode_settings(opt.map, model.settings());
    if (settings) {
        for (const pm::RegisterValue& v : *settings) {
            if (v.table == pm::ModbusTable::kCoil) {
                mapping->tab_bits[v.address - layout.coils.start] = static_cast<std::uint8_t>(v.value);
            } else {
                mapping->tab_registers[v.address - layout.holding.start] = v.value;
            }
        }
    }
    auto status = pm::encode_status(opt.map, model.status());
    if (status) {
        for (const pm::RegisterValue& v : *status)
            mapping->tab_input_registers[v.address - layout.input.start] = v.value;
    }
}

void VirtualLight::Impl::reply_exception(modbus_t* ctx, const std::uint8_t* query, std::uint8_t code) {
    if (modbus_reply_exception(ctx, query, code) >= 0) ++exceptions;
}

// 0 or the exception a real device answers.
std::uint8_t VirtualLight::Impl::execute(protocol::ByteSpan pdu, MonotonicUs now_us) {
    const std::uint8_t fc = pdu[0];
    // Anything outside the map's functions -- FC 0x17 included, whose bound
    // check libmodbus 3.1.6 skips -- is an illegal function, whatever its length.
    if (!is_known_function(fc)) return static_cast<std::uint8_t>(pm::ModbusException::kIllegalFunction);
    if (fc <= 0x04) {
        auto read = pm::decode_read_pdu(pdu);
        if (!read) return static_cast<std::uint8_t>(pm::exception_for(read.error()));
        return model.check_read(read->function, read->address, read->count);
    }
    auto write = pm::decode_write_pdu(pdu, values);
    if (!write) return static_cast<std::uint8_t>(pm::exception_for(write.error()));
    return model.write(write->function, write->address,
                       std::span<const std::uint16_t>(values.data(), write->count), now_us);
}

void VirtualLight::Impl::handle(modbus_t* ctx, const std::uint8_t* query, int length, bool rtu) {
    const int header = modbus_get_header_length(ctx);
    const int checksum = rtu ? static_cast<int>(kRtuChecksumBytes) : 0;
    if (length < header + 1 + checksum) return;
    const protocol::ByteSpan pdu(query + header, static_cast<std::size_t>(length - header - checksum));
    ++requests;
    const MonotonicUs now_us = drivers::monotonic_now_us();
    advance(now_us);
    // RTU broadcast (id 0): writes are executed, nothing is answered.
    const bool broadcast = rtu && query[0] == 0;
    if (world.faults.modbus_timeout.load()) {
        ++unanswered;  // TCP; on RTU the relay already swallowed it
        return;
    }
    if (const std::uint32_t code = world.faults.modbus_exception_code.load(); code != 0) {
        if (!broadcast) reply_exception(ctx, query, static_cast<std::uint8_t>(code));
        return;
    }
    const std::uint8_t exception = execute(pdu, now_us);
    publish();
    if (broadcast) return;
    if (exception != 0) {
        reply_exception(ctx, query, exception);
        return;
    }
    refresh_mapping();
    if (modbus_reply(ctx, query, length, mapping) >= 0) ++replies;
}

void VirtualLight::Impl::receive_rtu(std::uint8_t* query) {
    const int rc = modbus_receive(rtu_ctx, query);
    if (rc > 0) {
        handle(rtu_ctx, query, rc, true);
    } else if (rc == 0) {
        // for another slave id: ignored
    } else if (errno == EMBBADCRC) {
        ++bad_crc_requests;  // a damaged request gets no reply, as on a real bus
    } else {
        modbus_flush(rtu_ctx);  // half a frame or garbage: resynchronise
    }
}

// False when the client is gone (or sent garbage) and must be closed.
bool VirtualLight::Impl::receive_tcp(int fd, std::uint8_t* query) {
    modbus_set_socket(tcp_ctx, fd);
    const int rc = modbus_receive(tcp_ctx, query);
    if (rc > 0) handle(tcp_ctx, query, rc, false);
    modbus_set_socket(tcp_ctx, -1);
    return rc >= 0;
}

void VirtualLight::Impl::serve() {
    std::array<std::uint8_t, MODBUS_TCP_MAX_ADU_LENGTH> query{};  // >= MODBUS_RTU_MAX_ADU_LENGTH
    std::vector<pollfd> fds;
    fds.reserve(3 + opt.max_tcp_clients);
    for (;;) {
        const MonotonicUs now_us = drivers::monotonic_now_us();
        advance(now_us);
        publish();
        const MonotonicUs next_us = model.next_deadline_us();
        const int timeout_ms =
            next_us <= now_us
                ? 0
                : static_cast<int>(std::min<MonotonicUs>((next_us - now_us + 999) / 1000, 1000));

        fds.clear();
        fds.push_back({stop_r.get(), POLLIN, 0});
        const std::size_t rtu_at = fds.size();
        if (rtu_ctx != nullptr) fds.push_back({modbus_get_socket(rtu_ctx), POLLIN, 0});
        const std::size_t listen_at = fds.size();
        if (listen_fd) fds.push_back({listen_fd.get(), POLLIN, 0});
        const std::size_t clients_at = fds.size();
        for (const UniqueFd& c : clients) fds.push_back({c.get(), POLLIN, 0});

        if (::poll(fds.data(), fds.size(), timeout_ms) < 0) {
            if (errno == EINTR) continue;
            std::fprintf(stderr, "light: poll: %s; server thread stops\n", std::strerror(errno));
            return;
        }
        if (fds[0].revents != 0) return;
        if (rtu_ctx != nullptr && (fds[rtu_at].revents & POLLIN) != 0) receive_rtu(query.data());
        if (listen_fd && (fds[listen_at].revents & POLLIN) != 0) {
            UniqueFd client(::accept4(listen_fd.get(), nullptr, nullptr, SOCK_CLOEXEC));
            if (client && clients.size() < opt.max_tcp_clients) {
                const int one = 1;
                ::setsockopt(client.get(), IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
                clients.push_back(std::move(client));
                ++tcp_connections;
            }  // else: over the limit, closed at once
        }
        // Walk back so erasing keeps the remaining indices valid.
        for (std::size_t i = fds.size(); i > clients_at; --i) {
            const pollfd& p = fds[i - 1];
            if ((p.revents & (POLLIN | POLLHUP | POLLERR)) == 0) continue;
            if (!receive_tcp(p.fd, query.data()))
                clients.erase(clients.begin() + static_cast<long>(i - 1 - clients_at));
        }
    }
}

void VirtualLight::Impl::relay() {
    // The end of a reply frame is a silent gap, as on a real RTU line
    // (3.5 characters of 11 bits), but at least 1 ms: pty writes are
    // scheduled, not clocked.
    const auto gap_us =
        std::max<long>(1000, std::lround(3.5 * 11.0 * 1e6 / static_cast<double>(std::max(opt.baud, 1))));
    const timespec gap{0, gap_us * 1000};
    std::array<std::uint8_t, 512> buf{};
    std::array<std::uint8_t, MODBUS_RTU_MAX_ADU_LENGTH> frame{};
    std::uniform_real_distribution<double> percent(0.0, 100.0);
    for (;;) {
        std::array<pollfd, 3> fds{
            {{stop_r.get(), POLLIN, 0}, {b_master.get(), POLLIN, 0}, {a_master.get(), POLLIN, 0}}};
        if (::poll(fds.data(), fds.size(), -1) < 0) {
            if (errno == EINTR) continue;
            std::fprintf(stderr, "light: relay poll: %s; relay stops\n", std::strerror(errno));
            return;
        }
        if (fds[0].revents != 0) return;
        // Both slaves are held open (keep-alive fd, libmodbus), so a hang-up
        // should not happen; if it does, do not spin on it.
        constexpr short kBroken = POLLHUP | POLLERR | POLLNVAL;
        if (((fds[1].revents | fds[2].revents) & kBroken) != 0 &&
            ((fds[1].revents | fds[2].revents) & POLLIN) == 0)
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        if ((fds[1].revents & POLLIN) != 0) {  // firmware -> server: requests
            const ssize_t n = ::read(b_master.get(), buf.data(), buf.size());
            if (n > 0) {
                if (world.faults.modbus_timeout.load()) {
                    ++unanswered;  // the device is deaf: the bytes are lost
                } else {
                    write_some(a_master.get(), buf.data(), static_cast<std::size_t>(n));
                }
            }
        }
        if ((fds[2].revents & POLLIN) != 0) {  // server -> firmware: one reply frame
            std::size_t size = 0;
            for (;;) {
                const ssize_t n = ::read(a_master.get(), frame.data() + size, frame.size() - size);
                if (n > 0) size += static_cast<std::size_t>(n);
                if (size == frame.size()) break;
                pollfd more{a_master.get(), POLLIN, 0};
                if (::ppoll(&more, 1, &gap, nullptr) <= 0) break;
            }
            if (size == 0 || world.faults.modbus_timeout.load()) continue;
            const double pct = world.faults.modbus_crc_errors_pct.load();
            if (pct > 0.0 && size >= 3 && percent(rng) < pct) {
                frame[size - 1] ^= 0xFF;  // the CRC's high byte: the master must see a CRC error
                ++crc_corrupted;
            }
            write_some(b_master.get(), frame.data(), size);
        }
    }
}

VirtualLight::VirtualLight(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Expected<std::unique_ptr<VirtualLight>> VirtualLight::start(World& world,
                                                            const VirtualLightOptions& options) {
    const VirtualLightThermal& th = options.thermal;
    if (!options.tcp_enabled && !options.rtu_enabled)
        return invalid("neither tcp_enabled nor rtu_enabled is set");
    if (options.slave_id < 1 || options.slave_id > 247)
        return invalid("slave_id " + std::to_string(options.slave_id) + " is outside 1..247");
    if (options.baud <= 0) return invalid("baud " + std::to_string(options.baud) + " must be positive");
    if (options.max_tcp_clients < 1) return invalid("max_tcp_clients must be at least 1");
    if (!(th.time_constant_s > 0.0)) return invalid("thermal.time_constant_s must be > 0");
    if (!(th.full_power_rise_c >= 0.0)) return invalid("thermal.full_power_rise_c must be >= 0");
    if (!(th.clear_c < th.trip_c)) return invalid("thermal.clear_c must be below thermal.trip_c");
    if (th.step_ms < 1 || th.step_ms > 1000) return invalid("thermal.step_ms must be 1..1000");
    if (auto m = pm::validate(options.map); !m) return invalid("register map: " + m.error().message());

    auto impl = std::make_unique<Impl>(world, options, drivers::monotonic_now_us());
    Impl& s = *impl;
    const Layout& l = s.layout;
    s.mapping = modbus_mapping_new_start_address(l.coils.start, l.coils.count, 0, 0, l.holding.start,
                                                 l.holding.count, l.input.start, l.input.count);
    if (s.mapping == nullptr) return Status::from_errno(errno, "light: modbus_mapping_new_start_address");
    s.refresh_mapping();

    int fds[2];
    if (::pipe2(fds, O_CLOEXEC | O_NONBLOCK) != 0) return Status::from_errno(errno, "light: pipe2");
    s.stop_r.reset(fds[0]);
    s.stop_w.reset(fds[1]);
    if (options.tcp_enabled) {
        if (Status st = s.open_tcp(); !st) return st;
    }
    if (options.rtu_enabled) {
        if (Status st = s.open_rtu(); !st) return st;
    }
    s.publish();
    s.server_thread = std::thread([&s] { s.serve(); });
    if (options.rtu_enabled) s.relay_thread = std::thread([&s] { s.relay(); });
    return std::unique_ptr<VirtualLight>(new VirtualLight(std::move(impl)));
}

VirtualLight::~VirtualLight() {
    const std::uint8_t byte = 1;
    [[maybe_unused]] const auto n = ::write(impl_->stop_w.get(), &byte, 1);
    if (impl_->server_thread.joinable()) impl_->server_thread.join();
    if (impl_->relay_thread.joinable()) impl_->relay_thread.join();
}

std::vector<std::pair<std::string, std::string>> VirtualLight::endpoints() const {
    std::vector<std::pair<std::string, std::string>> out;
    if (impl_->listen_fd)
        out.emplace_back("modbus-tcp", impl_->opt.tcp_host + ":" + std::to_string(impl_->port));
    if (impl_->rtu_ctx != nullptr) {
        out.emplace_back("modbus-rtu", impl_->b_slave_path);
        if (!impl_->opt.rtu_link_path.empty()) out.emplace_back("modbus-rtu-link", impl_->opt.rtu_link_path);
    }
    return out;
}

std::uint16_t VirtualLight::tcp_port() const noexcept { return impl_->port; }

std::string VirtualLight::rtu_tty_path() const { return impl_->b_slave_path; }

VirtualLightCounters VirtualLight::counters() const noexcept {
    const Impl& s = *impl_;
    VirtualLightCounters c;
    c.requests = s.requests.load();
    c.replies = s.replies.load();
    c.exceptions = s.exceptions.load();
    c.unanswered = s.unanswered.load();
    c.crc_corrupted = s.crc_corrupted.load();
    c.bad_crc_requests = s.bad_crc_requests.load();
    c.tcp_connections = s.tcp_connections.load();
    c.watchdog_expiries = s.watchdog_expiries.load();
    c.overtemp_trips = s.overtemp_trips.load();
    return c;
}

}  // namespace emask::sim
