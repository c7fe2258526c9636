// A real libmodbus slave for tests, run in a thread by the test itself:
// over loopback TCP (127.0.0.1, an ephemeral port unless one is given) or over
// a pty pair in RTU mode (the server holds the master side, clients open the
// slave path: real RTU framing and CRC, no socat).
//
// The server loop follows docs/drivers.md (libmodbus 3.1.6 rules): reply when
// modbus_receive() > 0, ignore 0 (another slave id), skip bad-CRC requests
// without replying, otherwise close and re-accept (TCP) or flush (RTU). The
// mapping is guarded by the server's own mutex, since tests read it from
// another thread.
//
// Fault injection for the error-path tests: stop answering, answer late,
// corrupt the CRC of replies (RTU), answer chosen requests with an exception.
// Construction failures throw std::runtime_error (gtest reports them).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "emask/drivers/clock.hpp"
#include "emask/drivers/unique_fd.hpp"

namespace emask::drivers::testing {

struct AddressBlock {
    std::uint16_t start = 0;
    std::uint16_t count = 0;

    bool contains(std::uint16_t address, std::uint16_t n) const noexcept {
        return n > 0 && address >= start && address + n <= start + count;
    }
};

struct ServerLayout {
    AddressBlock coils;
    AddressBlock discrete_inputs;
    AddressBlock holding;
    AddressBlock input;
    int slave_id = 1;
};

// A request as the server decoded it.
struct ServerRequest {
    MonotonicUs at_us = 0;
    std::uint8_t function = 0;  // Modbus function code
    std::uint16_t address = 0;
    std::uint16_t count = 0;
    std::vector<std::uint16_t> values;  // written registers, or coils as 0/1
    bool is_write() const noexcept {
        return function == 5 || function == 6 || function == 15 || function == 16;
    }
};

// Returns a Modbus exception code to answer with instead of executing the
// request, or 0 to execute it normally. Called from the server thread.
using RequestValidator = std::function<std::uint8_t(const ServerRequest&)>;

class ModbusTestServer {
public:
    // Listens on 127.0.0.1:port (0 = an ephemeral port, see port()).
    static std::unique_ptr<ModbusTestServer> tcp(const ServerLayout& layout, std::uint16_t port = 0);
    // Creates a pty pair and serves RTU on its master side.
    static std::unique_ptr<ModbusTestServer> rtu_pty(const ServerLayout& layout);

    ~ModbusTestServer();
    ModbusTestServer(const ModbusTestServer&) = delete;
    ModbusTestServer& operator=(const ModbusTestServer&) = delete;

    // The URL a client uses: tcp:127.0.0.1:PORT:ID or rtu:/dev/pts/N:115200:8N1:ID.
    std::string url() const;
    std::uint16_t port() const noexcept { return port_; }
    const std::string& pty_path() const noexcept { return pty_path_; }

    // Stops the thread and closes every socket/fd (a TCP client sees the
    // connection close). Idempotent; the destructor calls it.
    void stop();

    // Fault injection (thread-safe).
    void set_silent(bool silent);                                // receive, never answer
    void delay_next_replies(int count, std::uint32_t delay_ms);  // answer late
    void corrupt_crc_of_next_replies(int count);                 // RTU only
    void set_validator(RequestValidator validator);

    // The mapping (thread-safe).
    std::uint16_t holding(std::uint16_t address) const;
    void set_holding(std::uint16_t address, std::uint16_t value);
    std::uint16_t input(std::uint16_t address) const;
    void set_input(std::uint16_t address, std::uint16_t value);
    bool coil(std::uint16_t address) const;
    void set_coil(std::uint16_t address, bool value);

    // Writes the server executed (answered normally), oldest first.
    std::vector<ServerRequest> writes() const;
    void clear_writes();
    std::uint64_t requests_received() const noexcept { return requests_.load(); }
    std::uint64_t connections_accepted() const noexcept { return accepts_.load(); }

private:
    struct Impl;
    explicit ModbusTestServer(std::unique_ptr<Impl> impl);
    void run();
    void handle(const std::uint8_t* query, int length);
    void reply_with_corrupted_crc(const std::uint8_t* query, int length);
    bool sleep_unless_stopped(std::uint32_t ms);

    std::unique_ptr<Impl> impl_;
    std::string pty_path_;
    std::uint16_t port_ = 0;
    std::atomic<std::uint64_t> requests_{0};
    std::atomic<std::uint64_t> accepts_{0};
    std::atomic<bool> stopping_{false};
    std::thread thread_;
};

}  // namespace emask::drivers::testing
