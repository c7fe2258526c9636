// Shared fixture of the storage worker tests: a real SessionStore in a temp
// dir, a FakeHost, and helpers to wait for the worker's events.
#pragma once

#include <poll.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "daemon/storage/storage_worker.hpp"
#include "fake_host.hpp"
#include "store_test_support.hpp"

namespace emask::firmware::daemon::test {

using firmware::test::bytes_of;
using firmware::test::open_limits;
using firmware::test::open_or_die;
using firmware::test::read_all;
using firmware::test::session_dir;

// A temporary store root, on /dev/shm when there is one: the store fsyncs at
// every commit, and on tmpfs those are free, so the listing tests that commit
// a hundred sessions stay fast. The store behaves the same on any file system.
class ScratchDir {
public:
    ScratchDir() {
        std::error_code ec;
        const bool shm = std::filesystem::is_directory("/dev/shm", ec) && ::access("/dev/shm", W_OK) == 0;
        std::string templ =
            (shm ? std::string("/dev/shm") : std::filesystem::temp_directory_path().string()) +
            "/emask-storage-XXXXXX";
        if (::mkdtemp(templ.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
        path_ = templ;
    }
    ~ScratchDir() {
        std::error_code ec;
        std::filesystem::remove_all(path_, ec);
    }
    ScratchDir(const ScratchDir&) = delete;
    ScratchDir& operator=(const ScratchDir&) = delete;
    std::string store() const { return path_ + "/sessions"; }

private:
    std::string path_;
};

// Waits for the next event (event_fd readable), up to `timeout`.
inline bool next_event(StorageWorker& worker, StorageEvent& out, std::chrono::milliseconds timeout = 2s) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (!worker.pop_event(out)) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0) return false;
        pollfd fd{worker.event_fd(), POLLIN, 0};
        ::poll(&fd, 1, static_cast<int>(left.count()));
    }
    return true;
}

inline std::vector<StorageEvent> drain_events(StorageWorker& worker) {
    std::vector<StorageEvent> events;
    StorageEvent e;
    while (worker.pop_event(e)) events.push_back(e);
    return events;
}

struct WorkerFixture {
    explicit WorkerFixture(hid::ReportSize size = hid::ReportSize::kFullSpeed,
                           StorageWorkerOptions options = {}, StoreLimits limits = open_limits())
        : host(size),
          store(open_or_die(tmp.store(), limits)),
          worker(StorageWorker::start(store, host, options)) {}

    // begin_session and wait for kSessionBegun; returns the id (0 on failure).
    SessionId begin(SessionKind kind = SessionKind::kTrack) {
        if (!worker->begin_session(kind, nlohmann::json{{"test", true}})) return 0;
        StorageEvent e;
        if (!next_event(*worker, e) || e.kind != StorageEvent::Kind::kSessionBegun) return 0;
        return e.session_id;
    }

    ScratchDir tmp;
    FakeHost host;
    SessionStore store;
    std::unique_ptr<StorageWorker> worker;
};

}  // namespace emask::firmware::daemon::test
