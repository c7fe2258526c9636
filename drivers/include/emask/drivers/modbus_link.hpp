// ModbusLink: a Modbus master talking to one slave (the light controller)
// over RTU (serial / RS-485) or TCP, the transport chosen at run time from the
// URL scheme (never #if). Both transports are libmodbus 3.1.6; there is no
// separate simulated backend, because the simulated world exposes a real
// libmodbus slave over a pty (rtu:) and over TCP (tcp:).
//
//   rtu:DEVICE:BAUD:FORMAT:SLAVE[:rs485]    rtu:/dev/ttyUSB0:115200:8N1:1:rs485
//   tcp:IPV4:PORT:UNIT                      tcp:127.0.0.1:1502:1
//
// Threads: a link owns one libmodbus context, which is not thread-safe. Use a
// link from one thread only (the firmware's I/O thread); do not share it.
//
// Failures are classified so callers can decide what to retry:
//   kTimeout       no (complete) reply within the per-call timeout. The link
//                  flushes the line right away; the next request first waits
//                  until a late-reply window has passed since the timeout
//                  (default: that call's timeout) and flushes again, so a
//                  late reply cannot answer it (RTU has no transaction id).
//   kProtocol      the slave answered wrongly: a CRC error, a malformed or
//                  mismatched reply, or an exception response, named, e.g.
//                  "illegal data address (exception 2)".
//   kDisconnected  the connection or device went away (TCP EPIPE, ECONNRESET,
//                  EBADF, ...; serial EIO/ENXIO), or it is down and waiting
//                  to reconnect. The link closes the context itself and
//                  reconnects on a later call with exponential back-off
//                  (libmodbus LINK recovery is not used: it can loop forever).
//   kInvalidArgument  a count, address range or timeout outside Modbus limits;
//                  nothing was sent.
// Every message names the URL and the operation.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "emask/drivers/status.hpp"

namespace emask::drivers {

// Modbus application limits per request (Modbus spec, libmodbus MODBUS_MAX_*).
inline constexpr std::size_t kModbusMaxReadRegisters = 125;
inline constexpr std::size_t kModbusMaxWriteRegisters = 123;
inline constexpr std::size_t kModbusMaxReadBits = 2000;
inline constexpr std::size_t kModbusMaxWriteBits = 1968;

enum class ModbusTransport : std::uint8_t { kRtu, kTcp };

// A parsed link URL.
struct ModbusLinkConfig {
    ModbusTransport transport = ModbusTransport::kTcp;
    std::string url;   // as written, for messages
    std::string what;  // the config key it came from, e.g. "light.modbus"
    // rtu:
    std::string device;  // e.g. /dev/ttyUSB0
    int baud = 0;        // one of the rates libmodbus maps to termios
    char parity = 'N';   // 'N', 'E' or 'O'
    int data_bits = 8;   // always 8 (Modbus RTU carries binary bytes)
    int stop_bits = 1;   // 1 or 2
    bool rs485 = false;  // ask the UART driver for RS-485 mode (TIOCSRS485)
    // tcp:
    std::string host;  // IPv4 dotted quad (no DNS in the I/O thread)
    int port = 0;      // 1..65535
    // both:
    int slave_id = 1;  // rtu 1..247; tcp unit id 1..247 or 255
};

// Parses a link URL. Errors (kInvalidArgument, message names `what` and the
// URL): unknown scheme; missing fields; a baud rate libmodbus does not know
// (it would silently use 9600); a format other than 8[NEO][12]; a slave id
// outside 1..247 (broadcast 0 gets no reply); a port outside 1..65535; a host
// that is not an IPv4 address; a trailing field other than "rs485".
Expected<ModbusLinkConfig> parse_modbus_url(std::string_view url, std::string_view what);

// Why the last call failed, for callers that decide about retries.
enum class ModbusErrorKind : std::uint8_t {
    kNone = 0,         // the last call succeeded
    kInvalidArgument,  // refused before sending
    kTimeout,          // no complete reply in time
    kBadCrc,           // RTU reply failed its CRC check
    kBadReply,         // malformed or mismatched reply (length, slave, function)
    kException,        // the slave sent an exception response
    kDisconnected,     // link down (closed by peer, device gone, reconnecting)
    kIo,               // another OS-level error
};

const char* to_string(ModbusErrorKind kind) noexcept;

struct ModbusError {
    ModbusErrorKind kind = ModbusErrorKind::kNone;
    std::uint8_t exception_code = 0;  // Modbus exception code when kind == kException
};

// The name of a Modbus exception code: 1 "illegal function", 2 "illegal data
// address", 3 "illegal data value", 4 "server device failure", 5
// "acknowledge", 6 "server device busy", 7 "negative acknowledge", 8 "memory
// parity error", 10 "gateway path unavailable", 11 "gateway target device
// failed to respond"; anything else "unknown exception".
const char* modbus_exception_name(std::uint8_t code) noexcept;

// Comms health, counted per request on the wire (a caller's retries are
// separate requests).
struct ModbusLinkCounters {
    std::uint64_t requests = 0;            // requests sent (or attempted)
    std::uint64_t timeouts = 0;            // kTimeout results
    std::uint64_t crc_errors = 0;          // replies with a bad CRC
    std::uint64_t bad_replies = 0;         // malformed or mismatched replies
    std::uint64_t exceptions = 0;          // exception responses
    std::uint64_t disconnects = 0;         // times the link was found broken
    std::uint64_t reconnect_attempts = 0;  // connect calls after a disconnect
    std::uint64_t reconnects = 0;          // ... of which succeeded
};

struct ModbusLinkOptions {
    // Bound on connecting (TCP connect; the serial open is immediate).
    std::uint32_t connect_timeout_ms = 500;
    // Back-off between reconnect attempts after a disconnect: the first
    // attempt waits `initial`, each failure doubles it up to `max`.
    std::uint32_t reconnect_backoff_initial_ms = 100;
    std::uint32_t reconnect_backoff_max_ms = 5000;
    // TCP only: this many consecutive timeouts are treated as a dead
    // connection (gateways that keep a half-open socket): close, reconnect.
    // 0 disables.
    std::uint32_t tcp_timeouts_before_reconnect = 3;
    // After a timeout, the next request is held back until this long after
    // it, then the line is flushed. 0 = the timed-out call's own timeout.
    std::uint32_t late_reply_window_ms = 0;
};

class ModbusLink {
public:
    virtual ~ModbusLink() = default;
    ModbusLink() = default;
    ModbusLink(const ModbusLink&) = delete;
    ModbusLink& operator=(const ModbusLink&) = delete;

    // FC 01: reads out.size() coils (1..2000) starting at `address`.
    virtual Status read_coils(std::uint16_t address, std::span<bool> out, std::uint32_t timeout_ms) = 0;
    // FC 05: writes one coil.
    virtual Status write_coil(std::uint16_t address, bool value, std::uint32_t timeout_ms) = 0;
    // FC 15: writes values.size() coils (1..1968).
    virtual Status write_coils(std::uint16_t address, std::span<const bool> values,
                               std::uint32_t timeout_ms) = 0;
    // FC 03: reads out.size() holding registers (1..125).
    virtual Status read_holding_registers(std::uint16_t address, std::span<std::uint16_t> out,
                                          std::uint32_t timeout_ms) = 0;
    // FC 04: reads out.size() input registers (1..125).
    virtual Status read_input_registers(std::uint16_t address, std::span<std::uint16_t> out,
                                        std::uint32_t timeout_ms) = 0;
    // FC 06: writes one holding register.
    virtual Status write_register(std::uint16_t address, std::uint16_t value, std::uint32_t timeout_ms) = 0;
    // FC 16: writes values.size() holding registers (1..123).
    virtual Status write_registers(std::uint16_t address, std::span<const std::uint16_t> values,
                                   std::uint32_t timeout_ms) = 0;
    // (FC 0x17 read/write registers is deliberately not offered: libmodbus
    // 3.1.6 skips a bound check there.)

    // Every call above: timeout_ms must be 1..60000 (kInvalidArgument
    // otherwise); the address range must fit in 0..65535; see the header
    // comment for the failure codes.

    // The classification of the last call's failure (kNone after a success).
    virtual ModbusError last_error() const noexcept = 0;
    virtual const ModbusLinkCounters& counters() const noexcept = 0;
    virtual const ModbusLinkConfig& config() const noexcept = 0;
    // True while the transport is open (false while waiting to reconnect).
    virtual bool connected() const noexcept = 0;
};

// Parses `url` and connects. Errors: those of parse_modbus_url
// (kInvalidArgument); kNotFound when the serial device does not exist;
// kPermission when it may not be opened (dialout group?); kBusy; kDisconnected
// when a TCP server refuses or is unreachable; kTimeout when a TCP connect
// does not complete within connect_timeout_ms; kIo otherwise (e.g. the RS-485
// ioctl failing with something other than ENOTTY, which is tolerated because
// ptys and most USB adapters switch direction in hardware). Messages name
// `what`, the URL and the device.
Expected<std::unique_ptr<ModbusLink>> open_modbus_link(std::string_view url, std::string_view what,
                                                       const ModbusLinkOptions& options = {});

}  // namespace emask::drivers
