// ModbusLink on libmodbus 3.1.6, for both rtu: and tcp: URLs.
//
// libmodbus facts this file relies on (docs/drivers.md, "Light controller"):
//  - error recovery stays NONE: LINK recovery retries forever and can hang;
//    we close and reconnect ourselves, with back-off;
//  - after ETIMEDOUT nothing flushes unless we do, so a late reply would
//    answer the next request: flush at once, and before the next request
//    wait out a late-reply window and flush again (what libmodbus' own LINK
//    recovery does: sleep one response timeout, then flush);
//  - the byte timeout is disabled (0/0) so the response timeout bounds the
//    whole reply and a call never outlives its deadline;
//  - modbus_rtu_set_serial_mode only works after connect and fails with
//    ENOTTY on ptys and most USB adapters, which is tolerated;
//  - modbus_strerror is not thread-safe and is not used.
#include <modbus.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <string>
#include <thread>

#include "emask/drivers/clock.hpp"
#include "emask/drivers/modbus_link.hpp"

namespace emask::drivers {
namespace {

constexpr std::uint32_t kMaxTimeoutMs = 60'000;

struct ContextDeleter {
    void operator()(modbus_t* ctx) const noexcept {
        modbus_close(ctx);  // no-op when not connected
        modbus_free(ctx);
    }
};
using Context = std::unique_ptr<modbus_t, ContextDeleter>;

// What a request was, for messages (only formatted on the error path).
struct Op {
    const char* name;  // "read holding registers"
    std::uint16_t address;
    std::size_t count;  // 0 for single-item functions

    std::string describe() const {
        std::string s = name;
        s += ' ';
        s += std::to_string(address);
        if (count > 1) s += ".." + std::to_string(address + count - 1);
        return s;
    }
};

bool is_disconnect_errno(int err) noexcept {
    switch (err) {
        case EPIPE:
        case ECONNRESET:
        case ECONNREFUSED:
        case ECONNABORTED:
        case ENOTCONN:
        case EBADF:
        case ESHUTDOWN:
        case ENETDOWN:
        case ENETUNREACH:
        case EHOSTUNREACH:
        case EIO:    // USB serial adapter unplugged
        case ENXIO:  // ... or its tty gone
        case ENODEV: return true;
        default: return false;
    }
}

void set_timeout(modbus_t* ctx, std::uint32_t timeout_ms) noexcept {
    modbus_set_response_timeout(ctx, timeout_ms / 1000U, (timeout_ms % 1000U) * 1000U);
}

class LibmodbusLink final : public ModbusLink {
public:
    LibmodbusLink(ModbusLinkConfig cfg, const ModbusLinkOptions& options, Context ctx)
        : cfg_(std::move(cfg)),
          options_(options),
          ctx_(std::move(ctx)),
          backoff_ms_(std::max<std::uint32_t>(1, options.reconnect_backoff_initial_ms)) {}

    // The first connect, reported with the device/host and a hint.
    Status connect_first() {
        const int err = connect_now();
        if (err == 0) return Status::ok();
        return open_error(err);
    }

    Status read_coils(std::uint16_t address, std::span<bool> out, std::uint32_t timeout_ms) override {
        const Op op{"read coils", address, out.size()};
        if (Status st = check_range(op, 1, kModbusMaxReadBits); !st) return st;
        std::array<std::uint8_t, kModbusMaxReadBits> bits{};
        Status st = transact(op, timeout_ms, [&](modbus_t* ctx) {
            return modbus_read_bits(ctx, address, static_cast<int>(out.size()), bits.data());
        });
        if (st) {
            for (std::size_t i = 0; i < out.size(); ++i) out[i] = bits[i] != 0;
        }
        return st;
    }

    Status write_coil(std::uint16_t address, bool value, std::uint32_t timeout_ms) override {
        const Op op{"write coil", address, 1};
        return transact(op, timeout_ms,
                        [&](modbus_t* ctx) { return modbus_write_bit(ctx, address, value ? 1 : 0); });
    }

    Status write_coils(std::uint16_t address, std::span<const bool> values,
                       std::uint32_t timeout_ms) override {
        const Op op{"write coils", address, values.size()};
        if (Status st = check_range(op, 1, kModbusMaxWriteBits); !st) return st;
        std::array<std::uint8_t, kModbusMaxWriteBits> bits{};
        for (std::size_t i = 0; i < values.size(); ++i) bits[i] = values[i] ? 1 : 0;
        return transact(op, timeout_ms, [&](modbus_t* ctx) {
            return modbus_write_bits(ctx, address, static_cast<int>(values.size()), bits.data());
        });
    }

    Status read_holding_registers(std::uint16_t address, std::span<std::uint16_t> out,
                                  std::uint32_t timeout_ms) override {
        const Op op{"read holding registers", address, out.size()};
        if (Status st = check_range(op, 1, kModbusMaxReadRegisters); !st) return st;
        return transact(op, timeout_ms, [&](modbus_t* ctx) {
            return modbus_read_registers(ctx, address, static_cast<int>(out.size()), out.data());
        });
    }

    Status read_input_registers(std::uint16_t address, std::span<std::uint16_t> out,
                                std::uint32_t timeout_ms) override {
        const Op op{"read input registers", address, out.size()};
        if (Status st = check_range(op, 1, kModbusMaxReadRegisters); !st) return st;
        return transact(op, timeout_ms, [&](modbus_t* ctx) {
            return modbus_read_input_registers(ctx, address, static_cast<int>(out.size()), out.data());
        });
    }

    Status write_register(std::uint16_t address, std::uint16_t value, std::uint32_t timeout_ms) override {
        const Op op{"write register", address, 1};
        return transact(op, timeout_ms,
                        [&](modbus_t* ctx) { return modbus_write_register(ctx, address, value); });
    }

    Status write_registers(std::uint16_t address, std::span<const std::uint16_t> values,
                           std::uint32_t timeout_ms) override {
        const Op op{"write registers", address, values.size()};
        if (Status st = check_range(op, 1, kModbusMaxWriteRegisters); !st) return st;
        return transact(op, timeout_ms, [&](modbus_t* ctx) {
            return modbus_write_registers(ctx, address, static_cast<int>(values.size()), values.data());
        });
    }

    ModbusError last_error() const noexcept override { return last_; }
    const ModbusLinkCounters& counters() const noexcept override { return counters_; }
    const ModbusLinkConfig& config() const noexcept override { return cfg_; }
    bool connected() const noexcept override { return connected_; }

private:
    // 0 on success, else the errno of the failure.
    int connect_now() {
        set_timeout(ctx_.get(), std::clamp<std::uint32_t>(options_.connect_timeout_ms, 1, kMaxTimeoutMs));
        rs485_failed_ = false;
        errno = 0;
        if (modbus_connect(ctx_.get()) == -1) {
            const int err = errno != 0 ? errno : EIO;
            modbus_close(ctx_.get());
            return err;
        }
        if (cfg_.transport == ModbusTransport::kRtu && cfg_.rs485) {
            // After connect (before it: EBADF). ENOTTY: the adapter or pty
            // switches direction in hardware, nothing to do.
            if (modbus_rtu_set_serial_mode(ctx_.get(), MODBUS_RTU_RS485) == -1 && errno != ENOTTY) {
                const int err = errno;
                modbus_close(ctx_.get());
                rs485_failed_ = true;
                return err;
            }
        }
        // Whatever a serial port buffered before we came must not be read as
        // the reply to our first request.
        modbus_flush(ctx_.get());
        connected_ = true;
        needs_flush_ = false;
        consecutive_timeouts_ = 0;
        return 0;
    }

    std::string endpoint() const {
        if (cfg_.transport == ModbusTransport::kRtu) return cfg_.device;
        return cfg_.host + ":" + std::to_string(cfg_.port);
    }

    Status open_error(int err) {
        std::string what = cfg_.what + " = \"" + cfg_.url + "\"";
        if (rs485_failed_) {
            const Status st =
                Status::from_errno(err, what + ": cannot switch " + cfg_.device + " to RS-485 mode");
            return Status(StatusCode::kIo, st.message());
        }
        if (cfg_.transport == ModbusTransport::kRtu) {
            Status st = Status::from_errno(err, what + ": cannot open " + cfg_.device);
            std::string hint;
            if (err == ENOENT || err == ENODEV || err == ENXIO)
                hint = " (is the RS-485 adapter plugged in? wiring: see docs/board-bringup.md)";
            else if (err == EACCES || err == EPERM)
                hint = " (is the user in the dialout group?)";
            else if (err == ENOTTY)
                hint = " (not a serial port)";
            return Status(st.code(), st.message() + hint);
        }
        if (err == EINPROGRESS || err == ETIMEDOUT) {
            return Status(StatusCode::kTimeout, what + ": no answer from " + endpoint() + " within " +
                                                    std::to_string(options_.connect_timeout_ms) +
                                                    " ms (is the controller powered and on the network?)");
        }
        Status st = Status::from_errno(err, what + ": cannot connect to " + endpoint());
        if (err == ECONNREFUSED) {
            return Status(StatusCode::kDisconnected,
                          st.message() + " (is the controller, gateway or simulator running?)");
        }
        return st;
    }

    Status check_range(const Op& op, std::size_t min, std::size_t max) {
        if (op.count < min || op.count > max) {
            last_ = {ModbusErrorKind::kInvalidArgument, 0};
            return Status(StatusCode::kInvalidArgument, op.describe() + " on " + cfg_.url + ": count " +
                                                            std::to_string(op.count) + " outside 1.." +
                                                            std::to_string(max));
        }
        if (op.address + op.count > 65536U) {
            last_ = {ModbusErrorKind::kInvalidArgument, 0};
            return Status(StatusCode::kInvalidArgument,
                          op.describe() + " on " + cfg_.url + ": range passes address 65535");
        }
        return Status::ok();
    }

    // Closes the transport and schedules a reconnect after the back-off.
    void drop(const std::string& reason) {
        modbus_close(ctx_.get());
        connected_ = false;
        needs_flush_ = false;
        ++counters_.disconnects;
        down_reason_ = reason;
        next_reconnect_us_ = monotonic_now_us() + static_cast<MonotonicUs>(backoff_ms_) * 1000U;
    }

    Status ensure_connected(const Op& op) {
        if (connected_) return Status::ok();
        const MonotonicUs now = monotonic_now_us();
        if (now < next_reconnect_us_) {
            const auto wait_ms = (next_reconnect_us_ - now + 999U) / 1000U;
            return Status(StatusCode::kDisconnected, op.describe() + ": link to " + cfg_.url + " is down (" +
                                                         down_reason_ + "); reconnecting in " +
                                                         std::to_string(wait_ms) + " ms");
        }
        ++counters_.reconnect_attempts;
        const int err = connect_now();
        if (err == 0) {
            ++counters_.reconnects;
            backoff_ms_ = std::max<std::uint32_t>(1, options_.reconnect_backoff_initial_ms);
            return Status::ok();
        }
        down_reason_ = open_error(err).message();
        backoff_ms_ = std::min<std::uint32_t>(backoff_ms_ * 2U,
                                              std::max(backoff_ms_, options_.reconnect_backoff_max_ms));
        next_reconnect_us_ = now + static_cast<MonotonicUs>(backoff_ms_) * 1000U;
        return Status(StatusCode::kDisconnected, op.describe() + ": reconnect failed: " + down_reason_ +
                                                     "; next attempt in " + std::to_string(backoff_ms_) +
                                                     " ms");
    }

    template <typename Fn>
    Status transact(const Op& op, std::uint32_t timeout_ms, Fn&& call) {
        last_ = {};
        if (timeout_ms == 0 || timeout_ms > kMaxTimeoutMs) {
            last_ = {ModbusErrorKind::kInvalidArgument, 0};
            return Status(StatusCode::kInvalidArgument, op.describe() + " on " + cfg_.url + ": timeout " +
                                                            std::to_string(timeout_ms) +
                                                            " ms outside 1..60000");
        }
        if (Status st = ensure_connected(op); !st) {
            last_ = {ModbusErrorKind::kDisconnected, 0};
            return st;
        }
        if (needs_flush_) {
            // A reply that arrives after an earlier timeout must not be taken
            // as the answer to this request (RTU has no transaction id): let
            // the late-reply window pass, then discard whatever came in.
            const MonotonicUs now = monotonic_now_us();
            if (now < quiet_until_us_)
                std::this_thread::sleep_for(std::chrono::microseconds(quiet_until_us_ - now));
            modbus_flush(ctx_.get());
            needs_flush_ = false;
        }
        set_timeout(ctx_.get(), timeout_ms);
        ++counters_.requests;
        errno = 0;
        if (call(ctx_.get()) != -1) {
            consecutive_timeouts_ = 0;
            return Status::ok();
        }
        return failure(op, errno, timeout_ms);
    }

    void flush_now() {
        modbus_flush(ctx_.get());
        needs_flush_ = true;  // and again before the next request
    }

    Status failure(const Op& op, int err, std::uint32_t timeout_ms) {
        if (err == ETIMEDOUT) {
            ++counters_.timeouts;
            last_ = {ModbusErrorKind::kTimeout, 0};
            flush_now();
            const std::uint32_t window_ms =
                options_.late_reply_window_ms != 0 ? options_.late_reply_window_ms : timeout_ms;
            quiet_until_us_ = monotonic_now_us() + static_cast<MonotonicUs>(window_ms) * 1000U;
            Status st(StatusCode::kTimeout, op.describe() + ": no answer from " + cfg_.url + " within " +
                                                std::to_string(timeout_ms) + " ms");
            if (cfg_.transport == ModbusTransport::kTcp && options_.tcp_timeouts_before_reconnect > 0 &&
                ++consecutive_timeouts_ >= options_.tcp_timeouts_before_reconnect) {
                drop(std::to_string(consecutive_timeouts_) + " consecutive timeouts");
            }
            return st;
        }
        consecutive_timeouts_ = 0;
        if (err == EMBBADCRC) {
            ++counters_.crc_errors;
            last_ = {ModbusErrorKind::kBadCrc, 0};
            flush_now();
            return Status(StatusCode::kProtocol,
                          op.describe() + ": reply from " + cfg_.url +
                              " failed its CRC check (noise, baud/parity mismatch or missing termination?)");
        }
        if (err >= EMBXILFUN && err <= EMBXGTAR) {
            const auto code = static_cast<std::uint8_t>(err - MODBUS_ENOBASE);
            ++counters_.exceptions;
            last_ = {ModbusErrorKind::kException, code};
            return Status(StatusCode::kProtocol, op.describe() + ": " + cfg_.url + " answered " +
                                                     modbus_exception_name(code) + " (exception " +
                                                     std::to_string(code) + ")");
        }
        if (err == EMBBADDATA || err == EMBBADEXC || err == EMBUNKEXC || err == EMBBADSLAVE) {
            ++counters_.bad_replies;
            last_ = {ModbusErrorKind::kBadReply, 0};
            flush_now();
            const char* why = err == EMBBADSLAVE  ? "a reply from another slave"
                              : err == EMBBADDATA ? "a malformed or mismatched reply"
                                                  : "an invalid exception response";
            return Status(StatusCode::kProtocol, op.describe() + ": " + cfg_.url + " sent " + why);
        }
        if (err == EMBMDATA) {  // unreachable: counts are checked before sending
            last_ = {ModbusErrorKind::kInvalidArgument, 0};
            return Status(StatusCode::kInvalidArgument,
                          op.describe() + " on " + cfg_.url + ": too many items");
        }
        if (is_disconnect_errno(err)) {
            last_ = {ModbusErrorKind::kDisconnected, 0};
            Status st = Status::from_errno(err, op.describe() + ": lost the link to " + cfg_.url);
            drop(st.message());
            return Status(StatusCode::kDisconnected,
                          st.message() + "; reconnecting in " + std::to_string(backoff_ms_) + " ms");
        }
        last_ = {ModbusErrorKind::kIo, 0};
        flush_now();
        return Status::from_errno(err, op.describe() + " on " + cfg_.url);
    }

    ModbusLinkConfig cfg_;
    ModbusLinkOptions options_;
    Context ctx_;
    bool connected_ = false;
    bool needs_flush_ = false;
    bool rs485_failed_ = false;
    std::uint32_t backoff_ms_;
    std::uint32_t consecutive_timeouts_ = 0;
    MonotonicUs next_reconnect_us_ = 0;
    MonotonicUs quiet_until_us_ = 0;  // after a timeout: no request before this
    std::string down_reason_;
    ModbusError last_{};
    ModbusLinkCounters counters_{};
};

}  // namespace

const char* to_string(ModbusErrorKind kind) noexcept {
    switch (kind) {
        case ModbusErrorKind::kNone: return "none";
        case ModbusErrorKind::kInvalidArgument: return "invalid-argument";
        case ModbusErrorKind::kTimeout: return "timeout";
        case ModbusErrorKind::kBadCrc: return "bad-crc";
        case ModbusErrorKind::kBadReply: return "bad-reply";
        case ModbusErrorKind::kException: return "exception";
        case ModbusErrorKind::kDisconnected: return "disconnected";
        case ModbusErrorKind::kIo: return "io-error";
    }
    return "unknown";
}

const char* modbus_exception_name(std::uint8_t code) noexcept {
    switch (code) {
        case 1: return "illegal function";
        case 2: return "illegal data address";
        case 3: return "illegal data value";
        case 4: return "server device failure";
        case 5: return "acknowledge";
        case 6: return "server device busy";
        case 7: return "negative acknowledge";
        case 8: return "memory parity error";
        case 10: return "gateway path unavailable";
        case 11: return "gateway target device failed to respond";
        default: return "unknown exception";
    }
}

Expected<std::unique_ptr<ModbusLink>> open_modbus_link(std::string_view url, std::string_view what,
                                                       const ModbusLinkOptions& options) {
    auto cfg = parse_modbus_url(url, what);
    if (!cfg) return cfg.status();
    const std::string key = cfg->what + " = \"" + cfg->url + "\"";

    Context ctx;
    if (cfg->transport == ModbusTransport::kRtu) {
        ctx.reset(
            modbus_new_rtu(cfg->device.c_str(), cfg->baud, cfg->parity, cfg->data_bits, cfg->stop_bits));
    } else {
        ctx.reset(modbus_new_tcp(cfg->host.c_str(), cfg->port));
    }
    if (!ctx) return Status::from_errno(errno, key + ": cannot create a libmodbus context");
    if (modbus_set_slave(ctx.get(), cfg->slave_id) == -1)
        return Status::from_errno(errno, key + ": slave id " + std::to_string(cfg->slave_id));
    modbus_set_error_recovery(ctx.get(), MODBUS_ERROR_RECOVERY_NONE);
    // 0/0 disables the inter-byte timeout: the response timeout then bounds
    // the whole reply.
    if (modbus_set_byte_timeout(ctx.get(), 0, 0) == -1)
        return Status::from_errno(errno, key + ": cannot disable the byte timeout");

    auto link = std::make_unique<LibmodbusLink>(std::move(*cfg), options, std::move(ctx));
    if (Status st = link->connect_first(); !st) return st;
    return std::unique_ptr<ModbusLink>(std::move(link));
}

}  // namespace emask::drivers
