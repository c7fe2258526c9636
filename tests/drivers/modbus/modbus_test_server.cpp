#include "modbus_test_server.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <modbus.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <stdexcept>

namespace emask::drivers::testing {
namespace {

[[noreturn]] void fail(const std::string& what) {
    throw std::runtime_error("modbus test server: " + what + ": " + std::strerror(errno));
}

std::uint16_t be16(const std::uint8_t* p) noexcept { return static_cast<std::uint16_t>((p[0] << 8) | p[1]); }

}  // namespace

struct ModbusTestServer::Impl {
    ServerLayout layout;
    bool is_tcp = false;
    modbus_t* ctx = nullptr;
    modbus_mapping_t* mapping = nullptr;
    UniqueFd listen_fd;      // tcp
    UniqueFd pty_master;     // rtu: the server's side
    UniqueFd pty_keepalive;  // rtu: a slave fd we hold so the master never sees a hang-up
    UniqueFd stop_r, stop_w;
    UniqueFd capture_r, capture_w;  // rtu: modbus_reply output, to corrupt it

    mutable std::mutex mu;  // mapping, writes, fault injection
    std::condition_variable stop_cv;
    bool silent = false;
    int delay_count = 0;
    std::uint32_t delay_ms = 0;
    int corrupt_count = 0;
    RequestValidator validator;
    std::vector<ServerRequest> writes;

    ~Impl() {
        if (ctx != nullptr) {
            if (is_tcp) modbus_close(ctx);  // the accepted client socket
            modbus_free(ctx);               // (rtu: the master fd is ours)
        }
        if (mapping != nullptr) modbus_mapping_free(mapping);
    }

    void make_mapping() {
        mapping = modbus_mapping_new_start_address(layout.coils.start, layout.coils.count,
                                                   layout.discrete_inputs.start, layout.discrete_inputs.count,
                                                   layout.holding.start, layout.holding.count,
                                                   layout.input.start, layout.input.count);
        if (mapping == nullptr) fail("modbus_mapping_new_start_address");
    }

    void make_stop_pipe() {
        int fds[2];
        if (::pipe2(fds, O_CLOEXEC | O_NONBLOCK) != 0) fail("pipe2");
        stop_r.reset(fds[0]);
        stop_w.reset(fds[1]);
    }

    // Bounds on a server thread that is mid-frame when asked to stop.
    void set_server_timeouts() const {
        modbus_set_indication_timeout(ctx, 0, 200'000);
        modbus_set_byte_timeout(ctx, 0, 200'000);
    }
};

ModbusTestServer::ModbusTestServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

std::unique_ptr<ModbusTestServer> ModbusTestServer::tcp(const ServerLayout& layout, std::uint16_t port) {
    auto impl = std::make_unique<Impl>();
    impl->layout = layout;
    impl->is_tcp = true;
    impl->make_mapping();
    impl->make_stop_pipe();

    impl->listen_fd.reset(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0));
    if (!impl->listen_fd) fail("socket");
    const int one = 1;
    ::setsockopt(impl->listen_fd.get(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(port);
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::bind(impl->listen_fd.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0)
        fail("bind 127.0.0.1:" + std::to_string(port));
    if (::listen(impl->listen_fd.get(), 4) != 0) fail("listen");
    socklen_t len = sizeof addr;
    if (::getsockname(impl->listen_fd.get(), reinterpret_cast<sockaddr*>(&addr), &len) != 0)
        fail("getsockname");

    impl->ctx = modbus_new_tcp("127.0.0.1", ntohs(addr.sin_port));
    if (impl->ctx == nullptr) fail("modbus_new_tcp");
    modbus_set_slave(impl->ctx, layout.slave_id);
    impl->set_server_timeouts();

    std::unique_ptr<ModbusTestServer> server(new ModbusTestServer(std::move(impl)));
    server->port_ = ntohs(addr.sin_port);
    server->thread_ = std::thread([s = server.get()] { s->run(); });
    return server;
}

std::unique_ptr<ModbusTestServer> ModbusTestServer::rtu_pty(const ServerLayout& layout) {
    auto impl = std::make_unique<Impl>();
    impl->layout = layout;
    impl->make_mapping();
    impl->make_stop_pipe();

    impl->pty_master.reset(::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC));
    if (!impl->pty_master) fail("posix_openpt");
    if (::grantpt(impl->pty_master.get()) != 0 || ::unlockpt(impl->pty_master.get()) != 0) fail("unlockpt");
    std::array<char, 128> name{};
    if (::ptsname_r(impl->pty_master.get(), name.data(), name.size()) != 0) fail("ptsname_r");
    const std::string path = name.data();

    // Raw from the start: with the default ECHO the server would read its
    // own replies back as requests.
    impl->pty_keepalive.reset(::open(path.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC));
    if (!impl->pty_keepalive) fail("open " + path);
    termios tio{};
    if (::tcgetattr(impl->pty_keepalive.get(), &tio) != 0) fail("tcgetattr");
    ::cfmakeraw(&tio);
    if (::tcsetattr(impl->pty_keepalive.get(), TCSANOW, &tio) != 0) fail("tcsetattr");

    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) fail("pipe2");
    impl->capture_r.reset(fds[0]);
    impl->capture_w.reset(fds[1]);
    ::fcntl(impl->capture_r.get(), F_SETFL, O_NONBLOCK);

    // The RTU context is never connected: it works on the pty master we
    // hand it, so libmodbus frames and checks CRCs exactly as on a UART.
    impl->ctx = modbus_new_rtu(path.c_str(), 115200, 'N', 8, 1);
    if (impl->ctx == nullptr) fail("modbus_new_rtu");
    modbus_set_slave(impl->ctx, layout.slave_id);  // an RTU server must know its own id
    modbus_set_socket(impl->ctx, impl->pty_master.get());
    impl->set_server_timeouts();

    std::unique_ptr<ModbusTestServer> server(new ModbusTestServer(std::move(impl)));
    server->pty_path_ = path;
    server->thread_ = std::thread([s = server.get()] { s->run(); });
    return server;
}

ModbusTestServer::~ModbusTestServer() { stop(); }

std::string ModbusTestServer::url() const {
    const std::string id = std::to_string(impl_->layout.slave_id);
    if (impl_->is_tcp) return "tcp:127.0.0.1:" + std::to_string(port_) + ":" + id;
    return "rtu:" + pty_path_ + ":115200:8N1:" + id;
}

void ModbusTestServer::stop() {
    if (!thread_.joinable()) return;
    {
        std::lock_guard lock(impl_->mu);
        stopping_ = true;
    }
    impl_->stop_cv.notify_all();
    const char byte = 1;
    [[maybe_unused]] const auto n = ::write(impl_->stop_w.get(), &byte, 1);
    thread_.join();
    if (impl_->is_tcp) {
        modbus_close(impl_->ctx);
        impl_->listen_fd.reset();
    }
}

bool ModbusTestServer::sleep_unless_stopped(std::uint32_t ms) {
    std::unique_lock lock(impl_->mu);
    return !impl_->stop_cv.wait_for(lock, std::chrono::milliseconds(ms), [this] { return stopping_.load(); });
}

void ModbusTestServer::run() {
    Impl& s = *impl_;
    std::array<std::uint8_t, MODBUS_TCP_MAX_ADU_LENGTH> query{};
    while (!stopping_) {
        if (s.is_tcp && modbus_get_socket(s.ctx) < 0) {
            pollfd fds[2] = {{s.listen_fd.get(), POLLIN, 0}, {s.stop_r.get(), POLLIN, 0}};
            if (::poll(fds, 2, -1) < 0 && errno != EINTR) return;
            if ((fds[1].revents & POLLIN) != 0) return;
            if ((fds[0].revents & POLLIN) != 0) {
                int listen_socket = s.listen_fd.get();
                if (modbus_tcp_accept(s.ctx, &listen_socket) >= 0) ++accepts_;
            }
            continue;
        }
        pollfd fds[2] = {{modbus_get_socket(s.ctx), POLLIN, 0}, {s.stop_r.get(), POLLIN, 0}};
        if (::poll(fds, 2, -1) < 0 && errno != EINTR) return;
        if ((fds[1].revents & POLLIN) != 0) return;
        if ((fds[0].revents & (POLLIN | POLLHUP | POLLERR)) == 0) continue;

        const int rc = modbus_receive(s.ctx, query.data());
        if (rc > 0) {
            handle(query.data(), rc);
        } else if (rc == 0) {
            continue;  // addressed to another slave id
        } else if (errno == EMBBADCRC) {
            continue;  // a bad request gets no reply (do not fall through to modbus_reply)
        } else if (s.is_tcp) {
            modbus_close(s.ctx);  // client gone or garbage: close and re-accept
        } else {
            modbus_flush(s.ctx);  // partial frame on the line: resynchronise
        }
    }
}

void ModbusTestServer::handle(const std::uint8_t* query, int length) {
    Impl& s = *impl_;
    const int hl = modbus_get_header_length(s.ctx);
    if (length < hl + 5) return;
    const std::uint8_t* pdu = query + hl;
    ServerRequest req;
    req.at_us = monotonic_now_us();
    req.function = pdu[0];
    req.address = be16(pdu + 1);
    switch (req.function) {
        case MODBUS_FC_WRITE_SINGLE_COIL:
            req.count = 1;
            req.values.push_back(be16(pdu + 3) == 0xFF00 ? 1 : 0);
            break;
        case MODBUS_FC_WRITE_SINGLE_REGISTER:
            req.count = 1;
            req.values.push_back(be16(pdu + 3));
            break;
        case MODBUS_FC_WRITE_MULTIPLE_COILS:
            req.count = be16(pdu + 3);
            for (int i = 0; i < req.count && hl + 6 + i / 8 < length; ++i)
                req.values.push_back((pdu[6 + i / 8] >> (i % 8)) & 1);
            break;
        case MODBUS_FC_WRITE_MULTIPLE_REGISTERS:
            req.count = be16(pdu + 3);
            for (int i = 0; i < req.count && hl + 7 + 2 * i < length; ++i)
                req.values.push_back(be16(pdu + 6 + 2 * i));
            break;
        default: req.count = be16(pdu + 3); break;
    }
    ++requests_;

    std::uint8_t exception = 0;
    bool delay = false;
    bool corrupt = false;
    std::uint32_t delay_ms = 0;
    RequestValidator validator;
    {
        std::lock_guard lock(s.mu);
        if (s.silent) return;
        validator = s.validator;
        if (s.delay_count > 0) {
            --s.delay_count;
            delay = true;
            delay_ms = s.delay_ms;
        }
        if (s.corrupt_count > 0 && !s.is_tcp) {
            --s.corrupt_count;
            corrupt = true;
        }
    }
    // libmodbus 3.1.6 skips a write bound check in FC 0x17: never serve it.
    if (req.function == MODBUS_FC_WRITE_AND_READ_REGISTERS) exception = MODBUS_EXCEPTION_ILLEGAL_FUNCTION;
    if (exception == 0 && validator) exception = validator(req);
    if (delay && !sleep_unless_stopped(delay_ms)) return;
    if (exception != 0) {
        modbus_reply_exception(s.ctx, query, exception);
        return;
    }

    std::lock_guard lock(s.mu);
    if (corrupt) {
        reply_with_corrupted_crc(query, length);
    } else {
        modbus_reply(s.ctx, query, length, s.mapping);
    }
    if (req.is_write()) {
        const AddressBlock& block =
            (req.function == MODBUS_FC_WRITE_SINGLE_COIL || req.function == MODBUS_FC_WRITE_MULTIPLE_COILS)
                ? s.layout.coils
                : s.layout.holding;
        if (block.contains(req.address, req.count)) s.writes.push_back(std::move(req));
    }
}

// Lets libmodbus build the reply into a pipe, flips a CRC byte, and sends
// the damaged frame down the pty. Called with the mutex held.
void ModbusTestServer::reply_with_corrupted_crc(const std::uint8_t* query, int length) {
    Impl& s = *impl_;
    modbus_set_socket(s.ctx, s.capture_w.get());
    modbus_reply(s.ctx, query, length, s.mapping);
    modbus_set_socket(s.ctx, s.pty_master.get());
    std::array<std::uint8_t, MODBUS_RTU_MAX_ADU_LENGTH> frame{};
    const ssize_t n = ::read(s.capture_r.get(), frame.data(), frame.size());
    if (n < 3) return;
    frame[static_cast<std::size_t>(n) - 1] ^= 0x5A;
    [[maybe_unused]] const auto w = ::write(s.pty_master.get(), frame.data(), static_cast<std::size_t>(n));
}

void ModbusTestServer::set_silent(bool silent) {
    std::lock_guard lock(impl_->mu);
    impl_->silent = silent;
}

void ModbusTestServer::delay_next_replies(int count, std::uint32_t delay_ms) {
    std::lock_guard lock(impl_->mu);
    impl_->delay_count = count;
    impl_->delay_ms = delay_ms;
}

void ModbusTestServer::corrupt_crc_of_next_replies(int count) {
    std::lock_guard lock(impl_->mu);
    impl_->corrupt_count = count;
}

void ModbusTestServer::set_validator(RequestValidator validator) {
    std::lock_guard lock(impl_->mu);
    impl_->validator = std::move(validator);
}

std::uint16_t ModbusTestServer::holding(std::uint16_t address) const {
    std::lock_guard lock(impl_->mu);
    return impl_->mapping->tab_registers[address - impl_->layout.holding.start];
}

void ModbusTestServer::set_holding(std::uint16_t address, std::uint16_t value) {
    std::lock_guard lock(impl_->mu);
    impl_->mapping->tab_registers[address - impl_->layout.holding.start] = value;
}

std::uint16_t ModbusTestServer::input(std::uint16_t address) const {
    std::lock_guard lock(impl_->mu);
    return impl_->mapping->tab_input_registers[address - impl_->layout.input.start];
}

void ModbusTestServer::set_input(std::uint16_t address, std::uint16_t value) {
    std::lock_guard lock(impl_->mu);
    impl_->mapping->tab_input_registers[address - impl_->layout.input.start] = value;
}

bool ModbusTestServer::coil(std::uint16_t address) const {
    std::lock_guard lock(impl_->mu);
    return impl_->mapping->tab_bits[address - impl_->layout.coils.start] != 0;
}

void ModbusTestServer::set_coil(std::uint16_t address, bool value) {
    std::lock_guard lock(impl_->mu);
    impl_->mapping->tab_bits[address - impl_->layout.coils.start] = value ? 1 : 0;
}

std::vector<ServerRequest> ModbusTestServer::writes() const {
    std::lock_guard lock(impl_->mu);
    return impl_->writes;
}

void ModbusTestServer::clear_writes() {
    std::lock_guard lock(impl_->mu);
    impl_->writes.clear();
}

}  // namespace emask::drivers::testing
