// Status and Expected<T>: how every driver call reports failure.
//
// Driver errors face a technician or an operator, so each carries a message
// that names the device (its URL) and, where it came from a board config,
// the config key — e.g. "can: no such CAN interface can0 (bus.can = socketcan:can0;
// is the interface up? see boards/README.md)". Building the message allocates;
// that only happens on the error path, never per frame.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <variant>

namespace emask::drivers {

enum class StatusCode : std::uint8_t {
    kOk = 0,
    kInvalidArgument,  // a bad URL, option or value from the caller or config
    kNotFound,         // the device, interface or line does not exist
    kPermission,       // it exists but we may not open it (groups, udev rules)
    kBusy,             // another process holds it
    kTimeout,          // no answer within the deadline
    kDisconnected,     // it went away (unplug, bus-off, peer closed)
    kProtocol,         // the peer answered, but wrongly (CRC, exception, abort code)
    kBadState,         // the call is not valid in the object's current state
    kUnsupported,      // the backend or device cannot do this
    kIo,               // any other OS-level failure (errno in the message)
};

const char* to_string(StatusCode code) noexcept;

class [[nodiscard]] Status {
public:
    Status() = default;  // ok
    Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

    static Status ok() { return {}; }
    // An error from errno after a failed syscall: "<what>: <strerror(err)>",
    // with the code derived from err (ENOENT/ENODEV -> kNotFound, EACCES ->
    // kPermission, ETIMEDOUT -> kTimeout, ...).
    static Status from_errno(int err, const std::string& what);

    bool is_ok() const noexcept { return code_ == StatusCode::kOk; }
    explicit operator bool() const noexcept { return is_ok(); }
    StatusCode code() const noexcept { return code_; }
    const std::string& message() const noexcept { return message_; }

    // Prefix the message with context, e.g. the config key: "light.modbus: ...".
    Status& prefix(const std::string& context);

private:
    StatusCode code_ = StatusCode::kOk;
    std::string message_;
};

// A value or a failed Status.
template <typename T>
class [[nodiscard]] Expected {
public:
    Expected(T value) : v_(std::move(value)) {}         // NOLINT: implicit by design
    Expected(Status status) : v_(std::move(status)) {}  // NOLINT: implicit by design

    bool has_value() const noexcept { return v_.index() == 0; }
    explicit operator bool() const noexcept { return has_value(); }
    T& value() & { return std::get<0>(v_); }
    const T& value() const& { return std::get<0>(v_); }
    T&& value() && { return std::get<0>(std::move(v_)); }
    T* operator->() { return &std::get<0>(v_); }
    const T* operator->() const { return &std::get<0>(v_); }
    T& operator*() & { return value(); }
    const T& operator*() const& { return value(); }
    T&& operator*() && { return std::move(*this).value(); }
    // The failure. Precondition: !has_value().
    const Status& status() const { return std::get<1>(v_); }

private:
    std::variant<T, Status> v_;
};

}  // namespace emask::drivers
