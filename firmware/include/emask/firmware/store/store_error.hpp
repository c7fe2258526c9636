// Typed errors of the session store (docs/firmware-store.md). Every error
// names the session id and, where one is involved, the file, so the daemon can
// log one clear line and answer the host with the matching ResultCode.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <variant>

#include "emask/protocol/hid/reply.hpp"

namespace emask::firmware {

enum class StoreErrorCode : std::uint8_t {
    kIo = 1,      // a system call failed (errno_value says which error)
    kNoSpace,     // the file system is full (ENOSPC/EDQUOT) or below StoreLimits.min_free_bytes
    kNotFound,    // no such session, or no such file in the session
    kBadName,     // a file name is not a valid blob name or is reserved
    kOutOfRange,  // an offset beyond the end of a file, or a file that would exceed 2^32 - 1 bytes
    kCorrupt,     // on-disk data disagrees with the manifest (size or CRC-32), or a manifest is unreadable
    kBusy,        // the session is being written, or a session is already being written
    kInvalidArgument,  // bad call (e.g. append() bytes not ending in '\n', metadata not a JSON object)
    kClosed,           // the SessionWriter was already committed or abandoned
};

// Short stable name, e.g. "no-space".
const char* to_string(StoreErrorCode code) noexcept;

struct StoreError {
    StoreErrorCode code = StoreErrorCode::kIo;
    std::uint32_t session_id = 0;  // 0 when no session is involved (e.g. opening the root)
    std::string file;              // file name inside the session, or a path; empty if none
    int errno_value = 0;           // errno of the failed system call, 0 if none
    std::string detail;            // what was being done, e.g. "fsync"

    // "session 42 file tracks.csv: no-space: write (No space left on device)"
    std::string message() const;
};

// The ResultCode the HID service answers a failed list-sessions, fetch-blob
// or delete-session with: kNotFound/kBadName -> not-found, kBusy -> busy,
// kOutOfRange/kInvalidArgument -> bad-argument, everything else -> storage-error.
protocol::hid::ResultCode to_result_code(StoreErrorCode code) noexcept;

// expected<T, StoreError> (std::expected is C++23).
template <typename T>
class [[nodiscard]] StoreResult {
public:
    StoreResult(T value) : v_(std::move(value)) {}           // NOLINT: implicit by design
    StoreResult(StoreError error) : v_(std::move(error)) {}  // NOLINT: implicit by design

    bool ok() const noexcept { return v_.index() == 0; }
    explicit operator bool() const noexcept { return ok(); }

    // Precondition: ok().
    T& value() & { return std::get<0>(v_); }
    const T& value() const& { return std::get<0>(v_); }
    T&& value() && { return std::get<0>(std::move(v_)); }
    T* operator->() { return &std::get<0>(v_); }
    const T* operator->() const { return &std::get<0>(v_); }
    T& operator*() & { return value(); }
    const T& operator*() const& { return value(); }

    // Precondition: !ok().
    const StoreError& error() const { return std::get<1>(v_); }

private:
    std::variant<T, StoreError> v_;
};

// The value of a StoreResult that carries no data.
struct Done {
    friend bool operator==(Done, Done) = default;
};
using StoreStatus = StoreResult<Done>;

}  // namespace emask::firmware
