// Thin, errno-preserving wrappers over the POSIX calls the store needs. Each
// returns a StoreError naming the session and file on failure; ENOSPC and
// EDQUOT become kNoSpace so the daemon can report "storage full".
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "emask/firmware/store/store_error.hpp"
#include "emask/protocol/bytes.hpp"

namespace emask::firmware::detail {

inline constexpr unsigned kFileMode = 0600;  // face data: owner only
inline constexpr unsigned kDirMode = 0700;

// Owns a file descriptor; closes it on destruction.
class Fd {
public:
    Fd() = default;
    explicit Fd(int fd) noexcept : fd_(fd) {}
    Fd(Fd&& other) noexcept : fd_(other.release()) {}
    Fd& operator=(Fd&& other) noexcept;
    Fd(const Fd&) = delete;
    Fd& operator=(const Fd&) = delete;
    ~Fd();

    int get() const noexcept { return fd_; }
    bool valid() const noexcept { return fd_ >= 0; }
    int release() noexcept;
    // close(2) and report its error (a deferred write error shows up here).
    int close() noexcept;

private:
    int fd_ = -1;
};

// A StoreError for the failed call `detail` with the current errno.
StoreError errno_error(std::uint32_t session_id, std::string file, const char* detail);

std::string join(const std::string& dir, const std::string& name);

// write(2) all of `bytes`, retrying on EINTR and short writes.
StoreStatus write_all(int fd, protocol::ByteSpan bytes, std::uint32_t id, const std::string& file);

// fsync a directory so renames and new entries in it are durable.
StoreStatus fsync_dir(const std::string& dir, std::uint32_t id);

// mkdir 0700; an existing directory is fine and is chmod-ed to 0700.
StoreStatus make_dir(const std::string& dir, std::uint32_t id);

// Writes `bytes` to DIR/TMP (0600, O_EXCL after removing a stale TMP),
// fsyncs it, renames it to DIR/NAME and fsyncs DIR.
StoreStatus atomic_write(const std::string& dir, const std::string& tmp_name, const std::string& name,
                         protocol::ByteSpan bytes, std::uint32_t id);

// Whole file as text. Errors: kNotFound (ENOENT), kIo.
StoreResult<std::string> read_text(const std::string& path, std::uint32_t id, const std::string& file);

struct SizeCrc {
    std::uint64_t size_bytes = 0;
    std::uint32_t crc32 = 0;
};
// Streams the file through CRC-32. Errors: kNotFound, kIo.
StoreResult<SizeCrc> size_and_crc(const std::string& path, std::uint32_t id, const std::string& file);

// Names in `dir` except "." and "..". Errors: kNotFound, kIo.
StoreResult<std::vector<std::string>> list_dir(const std::string& dir, std::uint32_t id);

// Unlinks every entry of a flat directory, then the directory. Errors: kIo.
StoreStatus remove_flat_dir(const std::string& dir, std::uint32_t id);

// CLOCK_REALTIME in µs since 1970 UTC.
std::uint64_t now_unix_us() noexcept;

}  // namespace emask::firmware::detail
