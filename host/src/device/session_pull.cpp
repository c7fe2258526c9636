#include "device/session_pull.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>

#include "device/session_files.hpp"
#include "emask/protocol/crc32.hpp"

namespace emask::host::device {
namespace {

namespace fs = std::filesystem;
namespace ph = protocol::hid;
using drivers::Status;
using drivers::StatusCode;

// The files each kind of session holds, for a session whose metadata.json is
// missing (the daemon died before writing it): each is then checked against
// the transfer's CRC-32 alone, which is the store's manifest value.
std::vector<std::string> known_files(ph::SessionKind kind) {
    if (kind == ph::SessionKind::kScan) return {"angles.csv", "panorama.png", "panorama_mask.png"};
    return {"tracks.csv"};
}

const char* kind_name(ph::SessionKind kind) { return kind == ph::SessionKind::kScan ? "scan" : "track"; }

drivers::Expected<std::vector<std::uint8_t>> read_whole(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return Status(StatusCode::kIo, path.string() + ": cannot open for reading");
    std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) return Status(StatusCode::kIo, path.string() + ": read failed");
    return bytes;
}

Status write_all(int fd, const std::uint8_t* data, std::size_t size, off_t at, const fs::path& path) {
    while (size > 0) {
        const ssize_t n = ::pwrite(fd, data, size, at);
        if (n < 0) {
            if (errno == EINTR) continue;
            return Status::from_errno(errno, path.string());
        }
        data += n;
        size -= static_cast<std::size_t>(n);
        at += n;
    }
    return Status::ok();
}

// Writes `bytes` to `path` through PATH.tmp and a rename, so a reader never
// sees half a file.
Status write_atomically(const fs::path& path, std::span<const std::uint8_t> bytes) {
    const fs::path tmp = path.string() + ".tmp";
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) return Status::from_errno(errno, tmp.string());
    Status s = write_all(fd, bytes.data(), bytes.size(), 0, tmp);
    if (s && ::fsync(fd) != 0) s = Status::from_errno(errno, tmp.string() + ": fsync");
    ::close(fd);
    if (s && ::rename(tmp.c_str(), path.c_str()) != 0)
        s = Status::from_errno(errno, path.string() + ": rename");
    return s;
}

// The .partial file being written while a blob arrives.
class PartialFile {
public:
    static drivers::Expected<PartialFile> open(const fs::path& path) {
        const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
        if (fd < 0) return Status::from_errno(errno, path.string());
        return PartialFile(fd, path);
    }
    PartialFile(PartialFile&& other) noexcept
        : fd_(std::exchange(other.fd_, -1)), path_(std::move(other.path_)) {}
    PartialFile& operator=(PartialFile&&) = delete;
    ~PartialFile() {
        if (fd_ >= 0) ::close(fd_);
    }
    // Bytes of the blob at `offset`; an earlier offset drops what followed.
    void put(std::uint64_t offset, std::span<const std::uint8_t> bytes) {
        if (!error_) return;  // keep the first failure
        if (offset < end_ && ::ftruncate(fd_, static_cast<off_t>(offset)) != 0) {
            error_ = Status::from_errno(errno, path_.string() + ": truncate");
            return;
        }
        error_ = write_all(fd_, bytes.data(), bytes.size(), static_cast<off_t>(offset), path_);
        end_ = offset + bytes.size();
    }
    void truncate_to(std::uint64_t size) {
        if (::ftruncate(fd_, static_cast<off_t>(size)) != 0 && error_)
            error_ = Status::from_errno(errno, path_.string() + ": truncate");
        end_ = size;
    }
    Status finish() {
        if (error_ && ::fsync(fd_) != 0) error_ = Status::from_errno(errno, path_.string() + ": fsync");
        return error_;
    }
    const Status& error() const { return error_; }

private:
    PartialFile(int fd, fs::path path) : fd_(fd), path_(std::move(path)) {}
    int fd_ = -1;
    fs::path path_;
    std::uint64_t end_ = 0;
    Status error_;
};

struct Totals {
    std::uint64_t done = 0;  // bytes of the files finished so far
    std::uint64_t all = 0;
};

class SessionPuller {
public:
    SessionPuller(DeviceClient& client, std::uint32_t id, fs::path dir, const PullProgress& progress,
                  std::chrono::milliseconds timeout)
        : client_(client), id_(id), dir_(std::move(dir)), progress_(progress), timeout_(timeout) {}

    // One file into dir/NAME. `want` is its table entry, or none when there
    // is no table (only the transfer's CRC then).
    drivers::Expected<PulledFile> pull(const std::string& name, std::optional<TableEntry> want) {
        const fs::path final_path = dir_ / name;
        const fs::path partial_path = dir_ / (name + ".partial");
        PulledFile out;
        out.name = name;
        if (want) {
            if (already_complete(final_path, *want)) {
                out.bytes = want->size_bytes;
                out.crc32 = want->crc32;
                totals_.done += want->size_bytes;
                report(name, want->size_bytes, want->size_bytes);
                return out;
            }
        }
        auto prefix = usable_partial(partial_path, want);
        if (!prefix) return prefix.status();
        auto fetched = fetch_into(name, partial_path, *prefix, want);
        if (!fetched && !prefix->empty() && fetched.status().code() == StatusCode::kProtocol) {
            // The bytes held were stale (the file changed, or they were
            // damaged): start that file again from 0, once.
            std::error_code ec;
            fs::remove(partial_path, ec);
            prefix->clear();
            fetched = fetch_into(name, partial_path, *prefix, want);
        }
        if (!fetched) return fetched.status();
        out.resumed_from = fetched->resumed_from;
        out.bytes = fetched->bytes;
        out.crc32 = fetched->crc32;
        out.fetched = true;
        std::error_code ec;
        fs::rename(partial_path, final_path, ec);
        if (ec)
            return Status(StatusCode::kIo, final_path.string() + ": rename from .partial: " + ec.message());
        totals_.done += out.bytes;
        return out;
    }

    Totals& totals() { return totals_; }

private:
    void report(const std::string& name, std::uint64_t file_done, std::uint64_t file_total) {
        if (progress_) progress_(name, file_done, file_total, totals_.done + file_done, totals_.all);
    }

    // True when dir/NAME is there with the table's size and CRC-32.
    static bool already_complete(const fs::path& path, const TableEntry& want) {
        std::error_code ec;
        if (!fs::is_regular_file(path, ec) || fs::file_size(path, ec) != want.size_bytes || ec) return false;
        auto bytes = read_whole(path);
        return bytes && protocol::crc32(*bytes) == want.crc32;
    }

    // What NAME.partial holds that a resume can start from (empty: none).
    static drivers::Expected<std::vector<std::uint8_t>> usable_partial(
        const fs::path& path, const std::optional<TableEntry>& want) {
        std::error_code ec;
        if (!fs::is_regular_file(path, ec)) return std::vector<std::uint8_t>{};
        auto bytes = read_whole(path);
        if (!bytes) return bytes.status();
        // Longer than the file is now: not a prefix of it.
        if (want && bytes->size() > want->size_bytes) bytes->clear();
        return bytes;
    }

    struct Fetched {
        std::uint64_t bytes = 0;
        std::uint32_t crc32 = 0;
        std::uint64_t resumed_from = 0;
    };

    drivers::Expected<Fetched> fetch_into(const std::string& name, const fs::path& partial_path,
                                          const std::vector<std::uint8_t>& prefix,
                                          const std::optional<TableEntry>& want) {
        auto file = PartialFile::open(partial_path);
        if (!file) return file.status();
        file->truncate_to(prefix.size());
        if (!file->error()) return file->error();
        std::uint64_t file_total = want ? want->size_bytes : 0;
        const BlobProgress on_progress = [&](std::uint64_t done, std::uint64_t total) {
            file_total = total;
            report(name, done, total);
        };
        const BlobSink sink = [&](std::uint64_t offset, std::span<const std::uint8_t> bytes) {
            file->put(offset, bytes);
        };
        auto rest = client_.fetch_blob(id_, name, timeout_, prefix, on_progress, sink);
        if (!rest) return rest.status();
        if (Status s = file->finish(); !s) return s;
        Fetched out;
        out.resumed_from = prefix.size();
        out.bytes = prefix.size() + rest->size();
        out.crc32 = protocol::crc32_update(protocol::crc32(prefix), *rest);
        if (want && (out.bytes != want->size_bytes || out.crc32 != want->crc32)) {
            char text[96];
            std::snprintf(text, sizeof text, ": %llu bytes, CRC-32 %08x; metadata.json says %llu bytes, %08x",
                          static_cast<unsigned long long>(out.bytes), out.crc32,
                          static_cast<unsigned long long>(want->size_bytes), want->crc32);
            return Status(StatusCode::kProtocol, "session " + std::to_string(id_) + " " + name + text);
        }
        report(name, out.bytes, std::max(file_total, out.bytes));
        return out;
    }

    DeviceClient& client_;
    std::uint32_t id_;
    fs::path dir_;
    const PullProgress& progress_;
    std::chrono::milliseconds timeout_;
    Totals totals_;
};

}  // namespace

drivers::Expected<PullResult> pull_session(DeviceClient& client, std::uint32_t session_id,
                                           const std::string& dir, const PullProgress& progress,
                                           std::chrono::milliseconds per_file_timeout) {
    const std::string what = "session " + std::to_string(session_id);
    auto sessions = client.list_sessions();
    if (!sessions)
        return Status(sessions.status().code(), "listing sessions: " + sessions.status().message());
    std::optional<ph::SessionEntry> entry;
    for (const ph::SessionEntry& e : *sessions)
        if (e.session_id == session_id) entry = e;
    if (!entry) {
        std::string ids;
        for (const ph::SessionEntry& e : *sessions)
            ids += (ids.empty() ? "" : " ") + std::to_string(e.session_id);
        return Status(StatusCode::kNotFound,
                      "no " + what + " on the appliance (it has: " + (ids.empty() ? "none" : ids) + ")");
    }
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) return Status(StatusCode::kIo, dir + ": cannot create the directory: " + ec.message());

    PullResult result;
    result.session_id = session_id;
    result.dir = dir;
    result.complete = entry->complete;
    result.kind = kind_name(entry->kind);

    SessionPuller puller(client, session_id, dir, progress, per_file_timeout);
    puller.totals().all = entry->total_bytes;

    // metadata.json first: its files table is what every other file is
    // checked against. It is small and fetched whole each time.
    std::optional<SessionTable> table;
    auto meta = client.fetch_blob(session_id, "metadata.json", per_file_timeout);
    if (meta) {
        auto parsed = parse_session_table(*meta);
        if (!parsed) return Status(parsed.status().code(), what + " " + parsed.status().message());
        table = std::move(*parsed);
        if (Status s = write_atomically(fs::path(dir) / "metadata.json", *meta); !s) return s;
        result.files.push_back({"metadata.json", meta->size(), protocol::crc32(*meta), true, 0});
        std::uint64_t all = meta->size();
        for (const TableEntry& e : table->files) all += e.size_bytes;
        puller.totals().all = all;
        puller.totals().done = meta->size();
        result.incomplete_reason = table->incomplete_reason;
    } else if (meta.status().code() != StatusCode::kNotFound) {
        return Status(meta.status().code(), what + ": " + meta.status().message());
    } else {
        result.incomplete_reason =
            "metadata.json is missing on the appliance (the daemon stopped before writing "
            "it); files checked against the transfer CRC-32 only";
    }
    if (result.complete && table) result.incomplete_reason.clear();

    // Every file is tried even after one fails, so that as much as possible
    // is on disk; the first failure is returned.
    std::optional<Status> first_error;
    if (table) {
        for (const TableEntry& e : table->files) {
            auto pulled = puller.pull(e.name, e);
            if (pulled)
                result.files.push_back(*pulled);
            else if (!first_error)
                first_error = pulled.status();
        }
    } else {
        for (const std::string& name : known_files(entry->kind)) {
            auto pulled = puller.pull(name, std::nullopt);
            if (pulled)
                result.files.push_back(*pulled);
            else if (pulled.status().code() != StatusCode::kNotFound && !first_error)
                first_error = pulled.status();
            if (!pulled && pulled.status().code() == StatusCode::kNotFound) {
                std::error_code ignored;
                fs::remove(fs::path(dir) / (name + ".partial"), ignored);  // not-found: nothing to keep
            }
        }
    }
    if (first_error) return *first_error;
    return result;
}

}  // namespace emask::host::device
