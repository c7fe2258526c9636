#include "posix_io.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <utility>

#include "emask/protocol/crc32.hpp"

namespace emask::firmware::detail {

Fd& Fd::operator=(Fd&& other) noexcept {
    if (this != &other) {
        close();
        fd_ = other.release();
    }
    return *this;
}

Fd::~Fd() { close(); }

int Fd::release() noexcept { return std::exchange(fd_, -1); }

int Fd::close() noexcept {
    if (fd_ < 0) return 0;
    // Linux closes the descriptor even when close() fails with EINTR, so it
    // is never retried.
    const int rc = ::close(std::exchange(fd_, -1));
    return rc == 0 ? 0 : errno;
}

StoreError errno_error(std::uint32_t session_id, std::string file, const char* detail) {
    const int err = errno;
    StoreError e;
    e.code = (err == ENOSPC || err == EDQUOT) ? StoreErrorCode::kNoSpace
             : err == ENOENT                  ? StoreErrorCode::kNotFound
                                              : StoreErrorCode::kIo;
    e.session_id = session_id;
    e.file = std::move(file);
    e.errno_value = err;
    e.detail = detail;
    return e;
}

std::string join(const std::string& dir, const std::string& name) { return dir + "/" + name; }

StoreStatus write_all(int fd, protocol::ByteSpan bytes, std::uint32_t id, const std::string& file) {
    std::size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
        if (n < 0) {
            if (errno == EINTR) continue;
            return errno_error(id, file, "write");
        }
        done += static_cast<std::size_t>(n);
    }
    return Done{};
}

StoreStatus fsync_dir(const std::string& dir, std::uint32_t id) {
    Fd fd(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
    if (!fd.valid()) return errno_error(id, dir, "open directory for fsync");
    if (::fsync(fd.get()) != 0) return errno_error(id, dir, "fsync directory");
    return Done{};
}

StoreStatus make_dir(const std::string& dir, std::uint32_t id) {
    if (::mkdir(dir.c_str(), kDirMode) == 0) return Done{};
    if (errno != EEXIST) return errno_error(id, dir, "mkdir");
    struct stat st {};
    if (::stat(dir.c_str(), &st) != 0) return errno_error(id, dir, "stat");
    if (!S_ISDIR(st.st_mode)) {
        errno = ENOTDIR;
        return errno_error(id, dir, "mkdir (exists and is not a directory)");
    }
    if ((st.st_mode & 07777) != kDirMode && ::chmod(dir.c_str(), kDirMode) != 0)
        return errno_error(id, dir, "chmod 0700");
    return Done{};
}

StoreStatus atomic_write(const std::string& dir, const std::string& tmp_name, const std::string& name,
                         protocol::ByteSpan bytes, std::uint32_t id) {
    const std::string tmp = join(dir, tmp_name);
    ::unlink(tmp.c_str());  // a stale temporary from an earlier failure
    Fd fd(::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, kFileMode));
    if (!fd.valid()) return errno_error(id, name, "create temporary");
    StoreStatus st = write_all(fd.get(), bytes, id, name);
    if (st && ::fsync(fd.get()) != 0) st = errno_error(id, name, "fsync");
    if (st) {
        if (const int err = fd.close(); err != 0) {
            errno = err;
            st = errno_error(id, name, "close");
        }
    }
    if (st && ::rename(tmp.c_str(), join(dir, name).c_str()) != 0) st = errno_error(id, name, "rename");
    if (!st) {
        // A failed write leaves nothing half-written under NAME; the caller
        // has the error and still holds the bytes.
        ::unlink(tmp.c_str());
        return st;
    }
    return fsync_dir(dir, id);
}

StoreResult<std::string> read_text(const std::string& path, std::uint32_t id, const std::string& file) {
    Fd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
    if (!fd.valid()) return errno_error(id, file, "open");
    std::string text;
    std::array<char, 4096> buf{};
    for (;;) {
        const ssize_t n = ::read(fd.get(), buf.data(), buf.size());
        if (n < 0) {
            if (errno == EINTR) continue;
            return errno_error(id, file, "read");
        }
        if (n == 0) break;
        text.append(buf.data(), static_cast<std::size_t>(n));
    }
    return text;
}

StoreResult<SizeCrc> size_and_crc(const std::string& path, std::uint32_t id, const std::string& file) {
    Fd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
    if (!fd.valid()) return errno_error(id, file, "open");
    SizeCrc out;
    std::array<std::uint8_t, 64 * 1024> buf{};
    for (;;) {
        const ssize_t n = ::read(fd.get(), buf.data(), buf.size());
        if (n < 0) {
            if (errno == EINTR) continue;
            return errno_error(id, file, "read");
        }
        if (n == 0) break;
        out.crc32 = protocol::crc32_update(out.crc32, {buf.data(), static_cast<std::size_t>(n)});
        out.size_bytes += static_cast<std::uint64_t>(n);
    }
    return out;
}

StoreResult<std::vector<std::string>> list_dir(const std::string& dir, std::uint32_t id) {
    DIR* d = ::opendir(dir.c_str());
    if (d == nullptr) return errno_error(id, dir, "opendir");
    std::vector<std::string> names;
    errno = 0;
    while (const dirent* ent = ::readdir(d)) {
        const std::string_view n = ent->d_name;
        if (n != "." && n != "..") names.emplace_back(n);
    }
    const int err = errno;
    ::closedir(d);
    if (err != 0) {
        errno = err;
        return errno_error(id, dir, "readdir");
    }
    return names;
}

StoreStatus remove_flat_dir(const std::string& dir, std::uint32_t id) {
    auto names = list_dir(dir, id);
    if (!names) return names.error();
    for (const auto& n : *names) {
        if (::unlink(join(dir, n).c_str()) != 0 && errno != ENOENT) return errno_error(id, n, "unlink");
    }
    if (::rmdir(dir.c_str()) != 0 && errno != ENOENT) return errno_error(id, dir, "rmdir");
    return Done{};
}

std::uint64_t now_unix_us() noexcept {
    timespec ts{};
    ::clock_gettime(CLOCK_REALTIME, &ts);
    return static_cast<std::uint64_t>(ts.tv_sec) * 1000000ULL +
           static_cast<std::uint64_t>(ts.tv_nsec) / 1000ULL;
}

}  // namespace emask::firmware::detail
