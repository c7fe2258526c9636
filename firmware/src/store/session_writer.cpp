// SessionWriter: files of one session in ROOT/.incoming/<id>/, then commit
// or abandon (docs/firmware-store.md, "Writing and committing").
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>

#include "emask/firmware/session_store.hpp"
#include "emask/protocol/crc32.hpp"
#include "emask/protocol/hid/command.hpp"
#include "store_state.hpp"

namespace emask::firmware {

using namespace detail;

namespace {

StoreError writer_error(StoreErrorCode code, SessionId id, std::string file, std::string detail) {
    StoreError e;
    e.code = code;
    e.session_id = id;
    e.file = std::move(file);
    e.detail = std::move(detail);
    return e;
}

StoreStatus check_name(const WriterState& w, std::string_view name) {
    const SessionId id = w.header.id;
    if (!protocol::hid::is_valid_blob_name(name) || name.size() > kMaxWriterNameChars)
        return writer_error(StoreErrorCode::kBadName, id, std::string(name),
                            "not a session file name (1..28 of [A-Za-z0-9._-], not starting with '.')");
    if (name == kManifestName || name.ends_with(kPartialSuffix))
        return writer_error(StoreErrorCode::kBadName, id, std::string(name), "reserved by the store");
    return Done{};
}

WriterFile* find_file(WriterState& w, std::string_view name) {
    for (auto& f : w.files)
        if (f.name == name) return &f;
    return nullptr;
}

StoreStatus check_open(const WriterState* w) {
    if (w == nullptr || w->closed)
        return writer_error(StoreErrorCode::kClosed, w ? w->header.id : 0, {}, "session already ended");
    return Done{};
}

StoreStatus sync_file(WriterState& w, WriterFile& f) {
    if (!f.fd.valid() || f.unsynced_bytes == 0) return Done{};
    // fdatasync also persists the file size, which is what the data needs.
    if (::fdatasync(f.fd.get()) != 0) return errno_error(w.header.id, f.name, "fdatasync");
    f.unsynced_bytes = 0;
    f.last_sync = std::chrono::steady_clock::now();
    ++w.sync_count;
    return Done{};
}

// Fsyncs and closes the appendable files and describes every file.
StoreResult<SessionInfo> close_files(WriterState& w) {
    SessionInfo info;
    info.id = w.header.id;
    info.kind = w.header.kind;
    info.created_unix_us = w.header.created_unix_us;
    info.metadata = w.header.metadata;
    for (auto& f : w.files) {
        if (f.fd.valid()) {
            if (::fsync(f.fd.get()) != 0) return errno_error(info.id, f.name, "fsync");
            if (const int err = f.fd.close(); err != 0) {
                errno = err;
                return errno_error(info.id, f.name, "close");
            }
        }
        info.files.push_back({f.name, f.size_bytes, f.crc32, f.appendable, 0, false});
    }
    std::sort(info.files.begin(), info.files.end(),
              [](const StoredFile& a, const StoredFile& b) { return a.name < b.name; });
    return info;
}

// Shared by commit() and abandon(): finalize, then publish under the lock.
StoreResult<CommitReport> end_session(WriterState& w, bool complete, std::string reason) {
    if (auto st = check_open(&w); !st) return st.error();
    auto info = close_files(w);
    if (!info) return info.error();
    info->complete = complete;
    info->incomplete_reason = std::move(reason);
    info->ended_unix_us = now_unix_us();
    if (auto st = finalize_session(*w.store, w.dir, *info); !st) return st.error();
    w.closed = true;
    CommitReport rep;
    rep.session = *info;
    std::lock_guard lock(w.store->mu);
    w.store->index[info->id] = std::move(*info);
    w.store->active = 0;
    // The new session is the newest, which retention never removes.
    auto retention = enforce_retention_locked(*w.store);
    if (!retention) return retention.error();
    rep.retention = std::move(*retention);
    return rep;
}

}  // namespace

SessionWriter::SessionWriter(std::unique_ptr<WriterState> state) : state_(std::move(state)) {}
SessionWriter::SessionWriter(SessionWriter&&) noexcept = default;

SessionWriter::~SessionWriter() {
    if (!state_ || state_->closed) return;
    if (!end_session(*state_, false, "writer destroyed before commit")) {
        // The files stay in .incoming; the next open() recovers them.
        std::lock_guard lock(state_->store->mu);
        state_->store->active = 0;
    }
}

SessionId SessionWriter::id() const noexcept { return state_ ? state_->header.id : 0; }
SessionKind SessionWriter::kind() const noexcept { return state_ ? state_->header.kind : SessionKind::kScan; }
std::uint64_t SessionWriter::bytes_written() const noexcept { return state_ ? state_->bytes_written : 0; }
std::uint64_t SessionWriter::append_sync_count() const noexcept { return state_ ? state_->sync_count : 0; }

StoreStatus SessionWriter::write_file(std::string_view name, protocol::ByteSpan bytes) {
    if (auto st = check_open(state_.get()); !st) return st;
    WriterState& w = *state_;
    if (auto st = check_name(w, name); !st) return st;
    if (find_file(w, name) != nullptr)
        return writer_error(StoreErrorCode::kBadName, w.header.id, std::string(name), "already written");
    if (bytes.size() > kMaxFileBytes)
        return writer_error(StoreErrorCode::kOutOfRange, w.header.id, std::string(name),
                            "file of 2^32 bytes or more cannot be fetched");
    const std::string n(name);
    if (auto st = atomic_write(w.dir, n + kPartialSuffix, n, bytes, w.header.id); !st) return st;
    WriterFile f;
    f.name = n;
    f.size_bytes = bytes.size();
    f.crc32 = protocol::crc32(bytes);
    w.files.push_back(std::move(f));
    w.bytes_written += bytes.size();
    return Done{};
}

StoreStatus SessionWriter::append(std::string_view name, protocol::ByteSpan bytes) {
    if (auto st = check_open(state_.get()); !st) return st;
    WriterState& w = *state_;
    const SessionId id = w.header.id;
    if (bytes.empty() || bytes.back() != '\n')
        return writer_error(StoreErrorCode::kInvalidArgument, id, std::string(name),
                            "append() takes whole lines: the bytes must end in '\\n'");
    WriterFile* f = find_file(w, name);
    if (f == nullptr) {
        if (auto st = check_name(w, name); !st) return st;
        // Record the file as appendable before it exists, so that recovery
        // knows to cut a torn last line from it.
        SessionHeader header = w.header;
        header.appendable.emplace_back(name);
        const std::string text = encode_header(header);
        if (auto st = atomic_write(w.dir, kHeaderTmp, kHeaderName,
                                   {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()}, id);
            !st)
            return st;
        w.header = std::move(header);
        WriterFile nf;
        nf.name = std::string(name);
        nf.appendable = true;
        nf.fd = Fd(::open(join(w.dir, nf.name).c_str(), O_WRONLY | O_CREAT | O_EXCL | O_APPEND | O_CLOEXEC,
                          kFileMode));
        if (!nf.fd.valid()) return errno_error(id, nf.name, "create");
        if (auto st = fsync_dir(w.dir, id); !st) return st;
        nf.last_sync = std::chrono::steady_clock::now();
        w.files.push_back(std::move(nf));
        f = &w.files.back();
    } else if (!f->appendable) {
        return writer_error(StoreErrorCode::kBadName, id, f->name, "written by write_file(), not appendable");
    }
    if (f->size_bytes + bytes.size() > kMaxFileBytes)
        return writer_error(StoreErrorCode::kOutOfRange, id, f->name, "file would reach 2^32 bytes");
    if (auto st = write_all(f->fd.get(), bytes, id, f->name); !st) {
        // A short write (e.g. the disk filled) would leave a torn line: cut
        // the file back to its last whole line so it stays well-formed.
        if (::ftruncate(f->fd.get(), static_cast<off_t>(f->size_bytes)) != 0) {
            StoreError e = st.error();
            e.detail += "; and cutting back the torn line failed";
            return e;
        }
        return st;
    }
    f->size_bytes += bytes.size();
    f->crc32 = protocol::crc32_update(f->crc32, bytes);
    f->unsynced_bytes += bytes.size();
    w.bytes_written += bytes.size();
    const auto& limits = w.store->limits;
    const bool by_bytes = f->unsynced_bytes >= limits.append_sync_bytes;
    const bool by_time = std::chrono::steady_clock::now() - f->last_sync >=
                         std::chrono::milliseconds(limits.append_sync_interval_ms);
    if (by_bytes || by_time) return sync_file(w, *f);
    return Done{};
}

StoreStatus SessionWriter::sync() {
    if (auto st = check_open(state_.get()); !st) return st;
    for (auto& f : state_->files)
        if (auto st = sync_file(*state_, f); !st) return st;
    return Done{};
}

StoreStatus SessionWriter::set_metadata(nlohmann::json metadata) {
    if (auto st = check_open(state_.get()); !st) return st;
    if (!metadata.is_object())
        return writer_error(StoreErrorCode::kInvalidArgument, state_->header.id, {},
                            "session metadata is not a JSON object");
    state_->header.metadata = std::move(metadata);
    return Done{};
}

StoreResult<CommitReport> SessionWriter::commit() {
    if (auto st = check_open(state_.get()); !st) return st.error();
    return end_session(*state_, true, {});
}

StoreResult<SessionInfo> SessionWriter::abandon(std::string_view reason) {
    if (auto st = check_open(state_.get()); !st) return st.error();
    auto rep = end_session(*state_, false, reason.empty() ? std::string("abandoned") : std::string(reason));
    if (!rep) return rep.error();
    return std::move(rep->session);
}

}  // namespace emask::firmware
