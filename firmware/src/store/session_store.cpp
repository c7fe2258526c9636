// SessionStore: open + crash recovery, queries, fetch-blob reads, deletion
// and retention. The write side is session_writer.cpp; the on-disk protocol
// is docs/firmware-store.md.
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <limits>
#include <set>

#include "emask/firmware/session_store.hpp"
#include "emask/protocol/crc32.hpp"
#include "emask/protocol/hid/command.hpp"
#include "store_state.hpp"

namespace emask::firmware {

using namespace detail;

const char* to_string(StoreErrorCode code) noexcept {
    switch (code) {
        case StoreErrorCode::kIo: return "io-error";
        case StoreErrorCode::kNoSpace: return "no-space";
        case StoreErrorCode::kNotFound: return "not-found";
        case StoreErrorCode::kBadName: return "bad-name";
        case StoreErrorCode::kOutOfRange: return "out-of-range";
        case StoreErrorCode::kCorrupt: return "corrupt";
        case StoreErrorCode::kBusy: return "busy";
        case StoreErrorCode::kInvalidArgument: return "invalid-argument";
        case StoreErrorCode::kClosed: return "closed";
    }
    return "unknown";
}

std::string StoreError::message() const {
    std::string m;
    if (session_id != 0) m += "session " + std::to_string(session_id);
    if (!file.empty()) m += (m.empty() ? "" : " ") + std::string("file ") + file;
    m += (m.empty() ? "" : ": ") + std::string(to_string(code));
    if (!detail.empty()) m += ": " + detail;
    if (errno_value != 0) m += std::string(" (") + std::strerror(errno_value) + ")";
    return m;
}

protocol::hid::ResultCode to_result_code(StoreErrorCode code) noexcept {
    using protocol::hid::ResultCode;
    switch (code) {
        case StoreErrorCode::kNotFound:
        case StoreErrorCode::kBadName: return ResultCode::kNotFound;
        case StoreErrorCode::kBusy: return ResultCode::kBusy;
        case StoreErrorCode::kOutOfRange:
        case StoreErrorCode::kInvalidArgument: return ResultCode::kBadArgument;
        default: return ResultCode::kStorageError;
    }
}

std::uint64_t SessionInfo::total_bytes() const noexcept {
    std::uint64_t sum = 0;
    for (const auto& f : files) sum += f.size_bytes;
    return sum;
}

const StoredFile* SessionInfo::find(std::string_view name) const noexcept {
    for (const auto& f : files)
        if (f.name == name) return &f;
    return nullptr;
}

protocol::hid::SessionEntry to_session_entry(const SessionInfo& info) noexcept {
    protocol::hid::SessionEntry e;
    e.session_id = info.id;
    e.kind = info.kind;
    e.complete = info.complete;
    e.created_unix_us = info.created_unix_us;
    e.total_bytes = static_cast<std::uint32_t>(std::min<std::uint64_t>(info.total_bytes(), 0xFFFFFFFFULL));
    e.file_count = static_cast<std::uint16_t>(std::min<std::size_t>(info.files.size(), 0xFFFF));
    return e;
}

namespace detail {

bool is_data_file_name(const std::string& name) noexcept {
    return name != kManifestName && protocol::hid::is_valid_blob_name(name);
}

StoreStatus finalize_session(const StoreState& store, const std::string& dir, const SessionInfo& info) {
    const std::string manifest = encode_manifest(info);
    // 0. Release the reserve: the manifest gets that space even on a full disk.
    ::unlink(join(dir, kReserveName).c_str());
    // 1. manifest.json is written whole (temporary, fsync, rename, fsync dir):
    //    the files it lists were fsynced by the caller, so once it exists its
    //    sizes and CRCs describe bytes that are on disk.
    if (auto st =
            atomic_write(dir, kManifestTmp, kManifestName,
                         {reinterpret_cast<const std::uint8_t*>(manifest.data()), manifest.size()}, info.id);
        !st)
        return st;
    // 2. The store's own dot-files are not part of the session.
    auto names = list_dir(dir, info.id);
    if (!names) return names.error();
    for (const auto& n : *names)
        if (!n.empty() && n.front() == '.') ::unlink(join(dir, n).c_str());
    if (auto st = fsync_dir(dir, info.id); !st) return st;
    // 3. The atomic step: the session appears in ROOT whole, or not at all.
    const std::string target = join(store.root, session_dir_name(info.id));
    if (::rename(dir.c_str(), target.c_str()) != 0)
        return errno_error(info.id, target, "rename into the store");
    // 4. Make the rename durable in both parents.
    if (auto st = fsync_dir(store.root, info.id); !st) return st;
    return fsync_dir(store.incoming, info.id);
}

namespace {

StoreError make_error(StoreErrorCode code, SessionId id, std::string file, std::string detail) {
    StoreError e;
    e.code = code;
    e.session_id = id;
    e.file = std::move(file);
    e.detail = std::move(detail);
    return e;
}

// Moves ROOT/<id> to .trash (atomic: a crash after this is finished by
// open()), then unlinks it. store.mu held.
StoreStatus remove_locked(StoreState& store, SessionId id) {
    const std::string name = session_dir_name(id);
    const std::string from = join(store.root, name), to = join(store.trash, name);
    if (::rename(from.c_str(), to.c_str()) != 0) {
        if (errno == ENOENT) store.index.erase(id);
        return errno_error(id, from, "rename to .trash");
    }
    store.index.erase(id);
    if (auto st = fsync_dir(store.root, id); !st) return st;
    if (auto st = remove_flat_dir(to, id); !st) return st;
    return fsync_dir(store.trash, id);
}

std::uint64_t stored_bytes_locked(const StoreState& store) {
    std::uint64_t sum = 0;
    for (const auto& [id, info] : store.index) sum += info.total_bytes();
    return sum;
}

bool over_limits(const StoreState& store, std::uint64_t bytes) {
    const auto& l = store.limits;
    return (l.max_sessions != 0 && store.index.size() > l.max_sessions) ||
           (l.max_bytes != 0 && bytes > l.max_bytes);
}

// Offset just past the last '\n' of the file (0 if none), reading backwards.
StoreResult<std::uint64_t> end_of_last_line(int fd, std::uint64_t size, SessionId id,
                                            const std::string& file) {
    std::array<char, 4096> buf{};
    std::uint64_t end = size;
    while (end > 0) {
        const std::uint64_t start = end > buf.size() ? end - buf.size() : 0;
        const auto len = static_cast<std::size_t>(end - start);
        const ssize_t n = ::pread(fd, buf.data(), len, static_cast<off_t>(start));
        if (n != static_cast<ssize_t>(len)) return errno_error(id, file, "pread (torn-line scan)");
        for (std::size_t i = len; i > 0; --i)
            if (buf[i - 1] == '\n') return start + i;
        end = start;
    }
    return std::uint64_t{0};
}

// Drops a torn last line of an appendable file so it holds whole lines only.
// Returns the bytes dropped.
StoreResult<std::uint64_t> truncate_torn_tail(const std::string& path, SessionId id,
                                              const std::string& file) {
    Fd fd(::open(path.c_str(), O_RDWR | O_CLOEXEC));
    if (!fd.valid()) return errno_error(id, file, "open (recovery)");
    struct stat st {};
    if (::fstat(fd.get(), &st) != 0) return errno_error(id, file, "fstat");
    const auto size = static_cast<std::uint64_t>(st.st_size);
    auto keep = end_of_last_line(fd.get(), size, id, file);
    if (!keep) return keep.error();
    if (*keep == size) return std::uint64_t{0};
    if (::ftruncate(fd.get(), static_cast<off_t>(*keep)) != 0) return errno_error(id, file, "ftruncate");
    if (::fsync(fd.get()) != 0) return errno_error(id, file, "fsync");
    return size - *keep;
}

// Describes every data file in `dir` as found now; appendable files are cut
// back to whole lines first. `detail` collects what was done.
StoreResult<std::vector<StoredFile>> scan_files(const std::string& dir, SessionId id,
                                                const std::vector<std::string>& appendable,
                                                std::string& detail) {
    auto names = list_dir(dir, id);
    if (!names) return names.error();
    std::sort(names->begin(), names->end());
    std::vector<StoredFile> files;
    for (const auto& n : *names) {
        if (!is_data_file_name(n)) continue;
        StoredFile f;
        f.name = n;
        f.appendable = std::find(appendable.begin(), appendable.end(), n) != appendable.end();
        f.partial = !f.appendable && n.size() > 4 && n.ends_with(kPartialSuffix);
        if (f.appendable) {
            auto dropped = truncate_torn_tail(join(dir, n), id, n);
            if (!dropped) return dropped.error();
            f.truncated_bytes = *dropped;
            if (*dropped != 0) detail += "; " + n + ": dropped " + std::to_string(*dropped) + " torn bytes";
        }
        if (f.partial) detail += "; " + n + ": interrupted write kept as partial";
        auto sc = size_and_crc(join(dir, n), id, n);
        if (!sc) return sc.error();
        f.size_bytes = sc->size_bytes;
        f.crc32 = sc->crc32;
        files.push_back(std::move(f));
    }
    return files;
}

// Every listed file matches its size and CRC, and no other data file exists.
std::string check_against_manifest(const std::string& dir, const SessionInfo& info) {
    auto names = list_dir(dir, info.id);
    if (!names) return names.error().message();
    std::set<std::string> on_disk;
    for (const auto& n : *names)
        if (is_data_file_name(n)) on_disk.insert(n);
    for (const auto& f : info.files) {
        auto sc = size_and_crc(join(dir, f.name), info.id, f.name);
        if (!sc) return f.name + " missing";
        if (sc->size_bytes != f.size_bytes || sc->crc32 != f.crc32)
            return f.name + " differs from the manifest";
        on_disk.erase(f.name);
    }
    if (!on_disk.empty()) return *on_disk.begin() + " not in the manifest";
    return {};
}

SessionKind guess_kind(const std::string& dir, SessionId id) {
    auto names = list_dir(dir, id);
    if (names && std::find(names->begin(), names->end(), "tracks.csv") != names->end())
        return SessionKind::kTrack;
    return SessionKind::kScan;
}

// Turns ROOT/.incoming/<id> into a stored session (or removes it if it holds
// nothing at all), and records what was done.
StoreStatus recover_incoming(StoreState& store, SessionId id) {
    const std::string dir = join(store.incoming, session_dir_name(id));
    std::optional<SessionHeader> header;
    if (auto text = read_text(join(dir, kHeaderName), id, kHeaderName)) header = decode_header(*text);
    auto names = list_dir(dir, id);
    if (!names) return names.error();
    const bool has_data = std::any_of(names->begin(), names->end(), is_data_file_name);
    if (!header && !has_data) {
        // Crashed inside begin_session(), before it returned: nothing was captured.
        if (auto st = remove_flat_dir(dir, id); !st) return st;
        store.report.recovery.push_back(
            {RecoveryAction::What::kRemovedEmpty, id, "no header and no data files"});
        return fsync_dir(store.incoming, id);
    }

    std::string reason = "recovered after a crash or power loss";
    // A decodable manifest from an interrupted commit still knows the kind,
    // metadata and appendable files after the header was removed.
    std::optional<SessionInfo> from_manifest;
    if (auto text = read_text(join(dir, kManifestName), id, kManifestName)) {
        auto decoded = decode_manifest(*text);
        if (decoded.info && decoded.info->id == id && decoded.info->complete) {
            const std::string why = check_against_manifest(dir, *decoded.info);
            if (why.empty()) {
                // commit() had written and fsynced a manifest that every file
                // matches: only the rename was missing. Finish it.
                if (auto st = finalize_session(store, dir, *decoded.info); !st) return st;
                store.index[id] = *decoded.info;
                store.report.recovery.push_back(
                    {RecoveryAction::What::kRolledForward, id, "manifest verified"});
                return Done{};
            }
            reason += " during commit (" + why + ")";
            from_manifest = std::move(decoded.info);
        } else {
            reason += " during commit (manifest unusable: " +
                      (decoded.info ? std::string("wrong id or state") : decoded.error) + ")";
        }
    } else {
        reason += " (no manifest)";
    }

    SessionInfo info;
    info.id = id;
    info.complete = false;
    info.ended_unix_us = now_unix_us();
    std::vector<std::string> appendable;
    if (header) {
        info.kind = header->kind;
        info.created_unix_us = header->created_unix_us;
        info.metadata = header->metadata;
        appendable = header->appendable;
    } else if (from_manifest) {
        info.kind = from_manifest->kind;
        info.created_unix_us = from_manifest->created_unix_us;
        info.metadata = from_manifest->metadata;
        for (const auto& f : from_manifest->files)
            if (f.appendable) appendable.push_back(f.name);
    } else {
        info.kind = guess_kind(dir, id);
        reason += "; session header missing, kind guessed";
    }
    std::string detail;
    auto files = scan_files(dir, id, appendable, detail);
    if (!files) return files.error();
    info.files = std::move(*files);
    info.incomplete_reason = reason + detail;
    if (auto st = finalize_session(store, dir, info); !st) return st;
    store.report.recovery.push_back({RecoveryAction::What::kRecoveredIncomplete, id, info.incomplete_reason});
    store.index[id] = std::move(info);
    return Done{};
}

// Loads ROOT/<id>; an unreadable manifest is rebuilt (incomplete) from the files.
StoreStatus load_stored(StoreState& store, SessionId id) {
    const std::string dir = join(store.root, session_dir_name(id));
    std::string why;
    if (auto text = read_text(join(dir, kManifestName), id, kManifestName)) {
        auto decoded = decode_manifest(*text);
        if (decoded.info && decoded.info->id == id) {
            store.index[id] = std::move(*decoded.info);
            return Done{};
        }
        why = decoded.info ? "session_id does not match the directory" : decoded.error;
    } else {
        why = text.error().message();
    }
    SessionInfo info;
    info.id = id;
    info.kind = guess_kind(dir, id);
    info.ended_unix_us = now_unix_us();
    std::string detail;
    // Which files were appendable is lost with the manifest: none is cut.
    auto files = scan_files(dir, id, {}, detail);
    if (!files) return files.error();
    info.files = std::move(*files);
    info.incomplete_reason = "manifest unreadable (" + why + "); rebuilt from the files present" + detail;
    const std::string manifest = encode_manifest(info);
    if (auto st = atomic_write(dir, kManifestTmp, kManifestName,
                               {reinterpret_cast<const std::uint8_t*>(manifest.data()), manifest.size()}, id);
        !st)
        return st;
    store.report.recovery.push_back({RecoveryAction::What::kRebuiltManifest, id, info.incomplete_reason});
    store.index[id] = std::move(info);
    return Done{};
}

// mkdir -p with 0700 for every directory created.
StoreStatus make_dirs(const std::string& path) {
    for (std::size_t pos = 1; pos <= path.size(); ++pos) {
        if (pos != path.size() && path[pos] != '/') continue;
        const std::string prefix = path.substr(0, pos);
        if (::mkdir(prefix.c_str(), kDirMode) != 0 && errno != EEXIST) return errno_error(0, prefix, "mkdir");
    }
    return make_dir(path, 0);
}

}  // namespace

namespace {
// The header (so recovery knows the session) and the reserve, both durable.
StoreStatus prepare_incoming(const WriterState& w) {
    const SessionId id = w.header.id;
    const std::string header = encode_header(w.header);
    if (auto st = atomic_write(w.dir, kHeaderTmp, kHeaderName,
                               {reinterpret_cast<const std::uint8_t*>(header.data()), header.size()}, id);
        !st)
        return st;
    const std::string reserve = join(w.dir, kReserveName);
    Fd fd(::open(reserve.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, kFileMode));
    if (!fd.valid()) return errno_error(id, kReserveName, "create");
    if (const int err = ::posix_fallocate(fd.get(), 0, static_cast<off_t>(kReserveBytes)); err != 0) {
        errno = err;
        return errno_error(id, kReserveName, "posix_fallocate");
    }
    return fsync_dir(w.store->incoming, id);
}
}  // namespace

StoreResult<RetentionReport> enforce_retention_locked(StoreState& store) {
    RetentionReport rep;
    std::uint64_t bytes = stored_bytes_locked(store);
    if (over_limits(store, bytes) && !store.index.empty()) {
        const SessionId newest = store.index.rbegin()->first;
        // Complete sessions go first: an incomplete one may be the only
        // record of a session that crashed.
        std::vector<SessionId> order;
        for (const bool complete : {true, false})
            for (const auto& [id, info] : store.index)
                if (info.complete == complete && id != newest) order.push_back(id);
        for (const SessionId id : order) {
            if (!over_limits(store, bytes)) break;
            const SessionInfo& info = store.index.at(id);
            const RemovedSession removed{id, info.total_bytes(), info.complete};
            if (auto st = remove_locked(store, id); !st) return st.error();
            bytes -= removed.bytes;
            rep.removed.push_back(removed);
        }
    }
    rep.bytes_after = bytes;
    rep.sessions_after = static_cast<std::uint32_t>(store.index.size());
    rep.over_limit = over_limits(store, bytes);
    return rep;
}

}  // namespace detail

SessionStore::SessionStore(std::unique_ptr<StoreState> state) : state_(std::move(state)) {}
SessionStore::SessionStore(SessionStore&&) noexcept = default;
SessionStore& SessionStore::operator=(SessionStore&&) noexcept = default;
SessionStore::~SessionStore() = default;

const OpenReport& SessionStore::recovery_report() const noexcept { return state_->report; }
const std::string& SessionStore::root_dir() const noexcept { return state_->root; }

StoreResult<SessionStore> SessionStore::open(const std::string& root_dir, const StoreLimits& limits) {
    auto s = std::make_unique<StoreState>();
    s->root = root_dir;
    while (s->root.size() > 1 && s->root.back() == '/') s->root.pop_back();
    if (s->root.empty()) return make_error(StoreErrorCode::kInvalidArgument, 0, root_dir, "empty store path");
    s->incoming = join(s->root, kIncomingDir);
    s->trash = join(s->root, kTrashDir);
    s->limits = limits;
    if (auto st = make_dirs(s->root); !st) return st.error();
    if (auto st = make_dir(s->incoming, 0); !st) return st.error();
    if (auto st = make_dir(s->trash, 0); !st) return st.error();

    std::lock_guard lock(s->mu);
    // A remove() interrupted by the crash: the user asked for it, finish it.
    auto trash = list_dir(s->trash, 0);
    if (!trash) return trash.error();
    for (const auto& n : *trash) {
        if (auto st = remove_flat_dir(join(s->trash, n), parse_session_dir_name(n)); !st) return st.error();
        s->report.recovery.push_back({RecoveryAction::What::kFinishedDelete, parse_session_dir_name(n), n});
    }
    SessionId max_id = 0;
    auto entries = list_dir(s->root, 0);
    if (!entries) return entries.error();
    std::sort(entries->begin(), entries->end());
    for (const auto& n : *entries) {
        if (const SessionId id = parse_session_dir_name(n); id != 0) {
            if (auto st = load_stored(*s, id); !st) return st.error();
            max_id = std::max(max_id, id);
        } else if (n == kNextIdTmp) {
            ::unlink(join(s->root, n).c_str());
        }
    }
    auto incoming = list_dir(s->incoming, 0);
    if (!incoming) return incoming.error();
    std::sort(incoming->begin(), incoming->end());
    for (const auto& n : *incoming) {
        const SessionId id = parse_session_dir_name(n);
        if (id == 0) continue;  // not ours; left alone and documented
        max_id = std::max(max_id, id);
        if (auto st = recover_incoming(*s, id); !st) return st.error();
    }
    std::uint64_t next = static_cast<std::uint64_t>(max_id) + 1;
    if (auto text = read_text(join(s->root, kNextIdName), 0, kNextIdName)) {
        char* end = nullptr;
        const unsigned long long v = std::strtoull(text->c_str(), &end, 10);
        if (end != text->c_str() && v > next) next = v;
    }
    s->next_id = next > 0xFFFFFFFFULL ? 0 : static_cast<SessionId>(next);  // 0: ids exhausted
    auto rep = enforce_retention_locked(*s);
    if (!rep) return rep.error();
    s->report.retention = std::move(*rep);
    return SessionStore(std::move(s));
}

StoreResult<SessionWriter> SessionStore::begin_session(SessionKind kind, nlohmann::json metadata) {
    if (!metadata.is_object())
        return make_error(StoreErrorCode::kInvalidArgument, 0, {}, "session metadata is not a JSON object");
    StoreState& s = *state_;
    std::lock_guard lock(s.mu);
    if (s.active != 0)
        return make_error(StoreErrorCode::kBusy, s.active, {}, "a session is already being written");
    if (s.next_id == 0) return make_error(StoreErrorCode::kOutOfRange, 0, {}, "session ids exhausted");
    auto rep = enforce_retention_locked(s);
    if (!rep) return rep.error();
    struct statvfs vfs {};
    if (::statvfs(s.root.c_str(), &vfs) != 0) return errno_error(0, s.root, "statvfs");
    const std::uint64_t free_bytes = static_cast<std::uint64_t>(vfs.f_bavail) * vfs.f_frsize;
    if (free_bytes < s.limits.min_free_bytes)
        return make_error(StoreErrorCode::kNoSpace, 0, s.root,
                          std::to_string(free_bytes) + " bytes free, below the minimum of " +
                              std::to_string(s.limits.min_free_bytes));

    const SessionId id = s.next_id;
    // The id is made durable before any data exists, so it is never reused.
    const std::string next = std::to_string(static_cast<std::uint64_t>(id) + 1) + "\n";
    if (auto st = atomic_write(s.root, kNextIdTmp, kNextIdName,
                               {reinterpret_cast<const std::uint8_t*>(next.data()), next.size()}, id);
        !st)
        return st.error();
    s.next_id = id == 0xFFFFFFFFU ? 0 : id + 1;

    auto w = std::make_unique<WriterState>();
    w->store = &s;
    w->header.id = id;
    w->header.kind = kind;
    w->header.created_unix_us = now_unix_us();
    w->header.metadata = std::move(metadata);
    w->dir = join(s.incoming, session_dir_name(id));
    if (::mkdir(w->dir.c_str(), kDirMode) != 0) return errno_error(id, w->dir, "mkdir");
    if (auto st = prepare_incoming(*w); !st) {
        // Nothing was captured yet: leave no half-made session behind.
        (void)remove_flat_dir(w->dir, id);  // best effort: the first error is the one reported
        return st.error();
    }
    s.active = id;
    return SessionWriter(std::move(w));
}

std::vector<SessionInfo> SessionStore::list() const {
    std::lock_guard lock(state_->mu);
    std::vector<SessionInfo> out;
    out.reserve(state_->index.size());
    for (auto it = state_->index.rbegin(); it != state_->index.rend(); ++it) out.push_back(it->second);
    return out;
}

StoreResult<SessionInfo> SessionStore::info(SessionId id) const {
    std::lock_guard lock(state_->mu);
    const auto it = state_->index.find(id);
    if (it == state_->index.end())
        return make_error(StoreErrorCode::kNotFound, id, {},
                          id == state_->active ? "the session is still being written" : "no such session");
    return it->second;
}

StoreResult<StoredFile> SessionStore::file_info(SessionId id, std::string_view name) const {
    if (!protocol::hid::is_valid_blob_name(name))
        return make_error(StoreErrorCode::kBadName, id, std::string(name),
                          "not a blob name (1..32 of [A-Za-z0-9._-], not starting with '.')");
    auto session = info(id);
    if (!session) return session.error();
    const StoredFile* f = session->find(name);
    if (f == nullptr)
        return make_error(StoreErrorCode::kNotFound, id, std::string(name), "no such file in the session");
    const std::string path = join(join(state_->root, session_dir_name(id)), f->name);
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) {
        StoreError e = errno_error(id, f->name, "stat");
        if (e.code == StoreErrorCode::kNotFound) e.code = StoreErrorCode::kCorrupt;  // listed but gone
        return e;
    }
    if (static_cast<std::uint64_t>(st.st_size) != f->size_bytes)
        return make_error(StoreErrorCode::kCorrupt, id, f->name,
                          "size on disk " + std::to_string(st.st_size) + " bytes, manifest says " +
                              std::to_string(f->size_bytes));
    return *f;
}

StoreResult<ChunkRead> SessionStore::read_chunk(SessionId id, std::string_view name, std::uint64_t offset,
                                                protocol::MutableByteSpan out) const {
    auto f = file_info(id, name);
    if (!f) return f.error();
    if (offset > f->size_bytes)
        return make_error(StoreErrorCode::kOutOfRange, id, f->name,
                          "offset " + std::to_string(offset) + " is past the end (" +
                              std::to_string(f->size_bytes) + " bytes)");
    const std::string path = join(join(state_->root, session_dir_name(id)), f->name);
    Fd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
    if (!fd.valid()) return errno_error(id, f->name, "open");
    const auto want = static_cast<std::size_t>(std::min<std::uint64_t>(out.size(), f->size_bytes - offset));
    std::size_t got = 0;
    while (got < want) {
        const ssize_t n = ::pread(fd.get(), out.data() + got, want - got, static_cast<off_t>(offset + got));
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) return errno_error(id, f->name, "pread");
        if (n == 0)
            return make_error(StoreErrorCode::kCorrupt, id, f->name, "file shorter than the manifest");
        got += static_cast<std::size_t>(n);
    }
    return ChunkRead{got, protocol::crc32({out.data(), got})};
}

StoreResult<VerifyReport> SessionStore::verify(SessionId id) const {
    auto session = info(id);
    if (!session) return session.error();
    const std::string dir = join(state_->root, session_dir_name(id));
    VerifyReport rep;
    for (const auto& f : session->files) {
        VerifyReport::Mismatch m;
        m.file = f.name;
        m.expected_size_bytes = f.size_bytes;
        m.expected_crc32 = f.crc32;
        auto sc = size_and_crc(join(dir, f.name), id, f.name);
        if (!sc) {
            if (sc.error().code != StoreErrorCode::kNotFound) return sc.error();
            m.missing = true;
            rep.mismatches.push_back(m);
            continue;
        }
        m.actual_size_bytes = sc->size_bytes;
        m.actual_crc32 = sc->crc32;
        if (sc->size_bytes != f.size_bytes || sc->crc32 != f.crc32) rep.mismatches.push_back(m);
    }
    return rep;
}

StoreStatus SessionStore::remove(SessionId id) {
    std::lock_guard lock(state_->mu);
    if (id != 0 && id == state_->active)
        return make_error(StoreErrorCode::kBusy, id, {}, "the session is being written");
    if (state_->index.find(id) == state_->index.end())
        return make_error(StoreErrorCode::kNotFound, id, {}, "no such session");
    return remove_locked(*state_, id);
}

StoreResult<RetentionReport> SessionStore::enforce_retention() {
    std::lock_guard lock(state_->mu);
    return enforce_retention_locked(*state_);
}

std::uint32_t SessionStore::session_count() const {
    std::lock_guard lock(state_->mu);
    return static_cast<std::uint32_t>(state_->index.size());
}

std::uint64_t SessionStore::stored_bytes() const {
    std::lock_guard lock(state_->mu);
    return stored_bytes_locked(*state_);
}

}  // namespace emask::firmware
