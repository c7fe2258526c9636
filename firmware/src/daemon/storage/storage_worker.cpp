// The StorageWorker's posting side (any thread, never waiting) and its thread
// loop. The loop alternates between applying everything posted (records and
// session jobs in posting order) and one step of host work (one list part,
// one new request, one blob chunk), so host traffic never holds up records
// for longer than one HID send.
#include "daemon/storage/storage_worker.hpp"

#include <condition_variable>
#include <mutex>
#include <thread>
#include <utility>

#include "daemon/common/log.hpp"
#include "daemon/storage/blob_sender.hpp"
#include "daemon/storage/event_outbox.hpp"
#include "daemon/storage/fixed_ring.hpp"
#include "daemon/storage/host_replies.hpp"
#include "daemon/storage/record_ring.hpp"
#include "daemon/storage/session_recorder.hpp"
#include "daemon/storage/storage_counters.hpp"
#include "daemon/storage/storage_jobs.hpp"

namespace emask::firmware::daemon {

namespace hid = protocol::hid;

struct StorageWorker::Impl {
    Impl(SessionStore& s, HostReplySink& h, const StorageWorkerOptions& o)
        : store(s),
          host(h),
          options(o),
          events(o.event_queue, counters),
          recorder(s, counters, events),
          blobs(s, h, counters, o.reply_timeout),
          records(o.record_slots, o.record_slot_bytes),
          jobs(o.job_queue),
          host_requests(o.host_queue) {}

    // ---- posting side (under inbox_mutex) ----
    bool post_job(SessionJob&& job);
    bool post_host_request(HostRequest&& request);

    // ---- worker thread ----
    void run();
    bool answering() const noexcept { return blobs.active() || next_list_part < list_parts.size(); }
    // Applies records and jobs in posting order, at most one queue's worth
    // (so a producer that never stops cannot starve the host). False if there was nothing.
    bool apply_posted_work();
    void apply(SessionJob& job);
    void serve_host_step();
    void handle(const HostRequest& request);
    void shut_down();

    SessionStore& store;
    HostReplySink& host;
    const StorageWorkerOptions options;
    StorageCounters counters;
    EventOutbox events;
    SessionRecorder recorder;
    BlobSender blobs;
    std::vector<hid::Reply> list_parts;  // the list-sessions answer being sent
    std::size_t next_list_part = 0;

    mutable std::mutex inbox_mutex;
    std::condition_variable work_posted;
    mutable std::condition_variable became_idle;
    RecordRing records;
    FixedRing<SessionJob> jobs;
    FixedRing<HostRequest> host_requests;
    std::uint64_t records_posted = 0;  // records accepted so far
    std::uint64_t records_taken = 0;   // records applied (or dropped) by the worker
    bool session_posted = false;       // a begin was posted and no commit/abandon since
    std::uint64_t generation = 0;      // of the latest posted (non-nested) begin
    bool idle = true;                  // the worker found nothing to do and waits
    bool stopping = false;
    std::thread thread;
};

bool StorageWorker::Impl::post_job(SessionJob&& job) {
    {
        std::lock_guard<std::mutex> lock(inbox_mutex);
        const bool needs_session = job.kind != SessionJob::Kind::kBegin;
        if (jobs.full() || (needs_session && !session_posted)) {
            counters.jobs_refused.fetch_add(1, std::memory_order_relaxed);
            return false;
        }
        job.records_before = records_posted;
        if (job.kind == SessionJob::Kind::kBegin) {
            job.nested_begin = session_posted;
            if (!session_posted) {
                session_posted = true;
                job.generation = ++generation;
            }
        } else if (job.kind == SessionJob::Kind::kCommit || job.kind == SessionJob::Kind::kAbandon) {
            session_posted = false;
        }
        jobs.try_push(std::move(job));
        idle = false;
    }
    work_posted.notify_one();
    return true;
}

bool StorageWorker::Impl::post_host_request(HostRequest&& request) {
    {
        std::lock_guard<std::mutex> lock(inbox_mutex);
        if (!host_requests.try_push(std::move(request))) {
            counters.host_requests_refused.fetch_add(1, std::memory_order_relaxed);
            return false;
        }
        idle = false;
    }
    counters.host_requests.fetch_add(1, std::memory_order_relaxed);
    work_posted.notify_one();
    return true;
}

void StorageWorker::Impl::run() {
    for (;;) {
        {
            std::unique_lock<std::mutex> lock(inbox_mutex);
            const auto has_work = [this] {
                return stopping || !records.empty() || !jobs.empty() || !host_requests.empty();
            };
            if (!answering() && !has_work()) {
                idle = true;
                became_idle.notify_all();
                work_posted.wait(lock, has_work);
            }
            if (stopping) break;
        }
        apply_posted_work();
        serve_host_step();
    }
    shut_down();
}

bool StorageWorker::Impl::apply_posted_work() {
    const std::size_t budget = records.capacity() + jobs.capacity();
    for (std::size_t done = 0; done < budget; ++done) {
        std::unique_lock<std::mutex> lock(inbox_mutex);
        if (!jobs.empty() && jobs.front().records_before == records_taken) {
            SessionJob job = jobs.take_front();
            lock.unlock();
            apply(job);
            continue;
        }
        if (records.empty()) return done > 0;
        // The slot stays queued (so the producer cannot reuse it) while it is written.
        const RecordRing::Record record = records.front();
        lock.unlock();
        recorder.append(record.name, record.text);
        lock.lock();
        records.pop_front();
        ++records_taken;
    }
    return true;
}

void StorageWorker::Impl::apply(SessionJob& job) {
    switch (job.kind) {
        case SessionJob::Kind::kBegin:
            if (job.nested_begin) {
                recorder.refuse_nested_begin();
            } else if (!recorder.begin(job.session_kind, std::move(job.metadata))) {
                // Refuse this session's records from now on, unless a newer begin was posted.
                std::lock_guard<std::mutex> lock(inbox_mutex);
                if (generation == job.generation) session_posted = false;
            }
            break;
        case SessionJob::Kind::kWriteFile: recorder.write_file(job.text, job.bytes); break;
        case SessionJob::Kind::kWritePng: recorder.write_png(job.text, job.image); break;
        case SessionJob::Kind::kSetMetadata: recorder.set_metadata(std::move(job.metadata)); break;
        case SessionJob::Kind::kCommit: recorder.commit(std::move(job.metadata)); break;
        case SessionJob::Kind::kAbandon: recorder.abandon(job.text, std::move(job.metadata)); break;
    }
}

void StorageWorker::Impl::serve_host_step() {
    if (next_list_part < list_parts.size()) {
        const bool sent =
            send_reply_counted(host, list_parts[next_list_part], options.reply_timeout, counters);
        // A host that is not reading asks again; the rest of this answer is dropped.
        next_list_part = sent ? next_list_part + 1 : list_parts.size();
        if (next_list_part == list_parts.size()) {
            list_parts.clear();
            next_list_part = 0;
        }
        return;
    }
    HostRequest request;
    bool have_request = false;
    {
        std::lock_guard<std::mutex> lock(inbox_mutex);
        if (!host_requests.empty()) {
            request = host_requests.take_front();
            have_request = true;
        }
    }
    if (have_request) handle(request);
    if (next_list_part == list_parts.size() && blobs.active()) blobs.send_next_chunk();
}

void StorageWorker::Impl::handle(const HostRequest& request) {
    switch (request.kind) {
        case HostRequest::Kind::kList: {
            const std::vector<SessionInfo> sessions = store.list();
            std::vector<hid::SessionEntry> entries;
            entries.reserve(sessions.size());
            for (const SessionInfo& info : sessions) entries.push_back(to_session_entry(info));
            list_parts =
                session_list_replies(request.request_id, entries, request.start_index, host.report_size());
            next_list_part = 0;
            break;
        }
        case HostRequest::Kind::kFetch: blobs.start(request.request_id, request.fetch); break;
        case HostRequest::Kind::kDelete: {
            if (blobs.active() && blobs.session() == request.session_id) blobs.abort("session deleted");
            const StoreStatus removed = store.remove(request.session_id);
            if (removed) {
                log_info("storage_session_deleted",
                         {{"session", static_cast<unsigned long>(request.session_id)}});
            } else {
                log_info("storage_delete_refused",
                         {{"session", static_cast<unsigned long>(request.session_id)},
                          {"error", removed.error().message()}});
            }
            const hid::ResultCode result =
                removed ? hid::ResultCode::kOk : to_result_code(removed.error().code);
            send_reply_counted(host, status_reply(request.request_id, hid::Opcode::kDeleteSession, result),
                               options.reply_timeout, counters);
            break;
        }
    }
}

void StorageWorker::Impl::shut_down() {
    while (apply_posted_work()) {
    }
    blobs.abort("daemon stopping");
    std::size_t dropped = 0;
    {
        std::lock_guard<std::mutex> lock(inbox_mutex);
        for (; !host_requests.empty(); ++dropped) (void)host_requests.take_front();
    }
    if (dropped > 0 || !list_parts.empty())
        log_notice("storage_host_requests_dropped",
                   {{"requests", static_cast<unsigned long>(dropped)},
                    {"list_parts", static_cast<unsigned long>(list_parts.size())},
                    {"why", "daemon stopping"}});
    recorder.abandon("daemon stopping", nullptr);
    std::lock_guard<std::mutex> lock(inbox_mutex);
    idle = true;
    became_idle.notify_all();
}

// ---- StorageWorker ----

std::unique_ptr<StorageWorker> StorageWorker::start(SessionStore& store, HostReplySink& host,
                                                    StorageWorkerOptions options) {
    auto impl = std::make_unique<Impl>(store, host, options);
    Impl* raw = impl.get();
    std::unique_ptr<StorageWorker> worker(new StorageWorker(std::move(impl)));
    raw->thread = std::thread([raw] { raw->run(); });
    return worker;
}

StorageWorker::StorageWorker(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

StorageWorker::~StorageWorker() {
    {
        std::lock_guard<std::mutex> lock(impl_->inbox_mutex);
        impl_->stopping = true;
    }
    impl_->work_posted.notify_all();
    if (impl_->thread.joinable()) impl_->thread.join();
}

bool StorageWorker::begin_session(SessionKind kind, nlohmann::json metadata) {
    SessionJob job;
    job.kind = SessionJob::Kind::kBegin;
    job.session_kind = kind;
    job.metadata = std::move(metadata);
    return impl_->post_job(std::move(job));
}

bool StorageWorker::append_record(std::string_view name, std::string_view text) {
    Impl& m = *impl_;
    // Only whole lines: a torn line would fail the store's append() for the whole session.
    const bool fits = !text.empty() && text.back() == '\n' && text.size() <= m.records.slot_bytes() &&
                      !name.empty() && name.size() <= RecordRing::kMaxNameChars;
    if (fits) {
        std::unique_lock<std::mutex> lock(m.inbox_mutex);
        if (m.session_posted && !m.records.full()) {
            m.records.push(name, text);
            ++m.records_posted;
            m.idle = false;
            lock.unlock();
            m.work_posted.notify_one();
            return true;
        }
    }
    m.counters.records_refused.fetch_add(1, std::memory_order_relaxed);
    return false;
}

std::size_t StorageWorker::record_slot_bytes() const noexcept { return impl_->records.slot_bytes(); }

bool StorageWorker::write_file(std::string name, std::vector<std::uint8_t> bytes) {
    SessionJob job;
    job.kind = SessionJob::Kind::kWriteFile;
    job.text = std::move(name);
    job.bytes = std::move(bytes);
    return impl_->post_job(std::move(job));
}

bool StorageWorker::write_png(std::string name, PngBuffer image) {
    SessionJob job;
    job.kind = SessionJob::Kind::kWritePng;
    job.text = std::move(name);
    job.image = std::move(image);
    return impl_->post_job(std::move(job));
}

bool StorageWorker::set_metadata(nlohmann::json metadata) {
    SessionJob job;
    job.kind = SessionJob::Kind::kSetMetadata;
    job.metadata = std::move(metadata);
    return impl_->post_job(std::move(job));
}

bool StorageWorker::commit(nlohmann::json final_metadata) {
    SessionJob job;
    job.kind = SessionJob::Kind::kCommit;
    job.metadata = std::move(final_metadata);
    return impl_->post_job(std::move(job));
}

bool StorageWorker::abandon(std::string reason, nlohmann::json final_metadata) {
    SessionJob job;
    job.kind = SessionJob::Kind::kAbandon;
    job.text = std::move(reason);
    job.metadata = std::move(final_metadata);
    return impl_->post_job(std::move(job));
}

bool StorageWorker::list_sessions(std::uint16_t request_id, std::uint16_t start_index) {
    HostRequest request;
    request.kind = HostRequest::Kind::kList;
    request.request_id = request_id;
    request.start_index = start_index;
    return impl_->post_host_request(std::move(request));
}

bool StorageWorker::fetch_blob(std::uint16_t request_id, const hid::FetchBlob& fetch) {
    HostRequest request;
    request.kind = HostRequest::Kind::kFetch;
    request.request_id = request_id;
    request.fetch = fetch;
    return impl_->post_host_request(std::move(request));
}

bool StorageWorker::delete_session(std::uint16_t request_id, SessionId id) {
    HostRequest request;
    request.kind = HostRequest::Kind::kDelete;
    request.request_id = request_id;
    request.session_id = id;
    return impl_->post_host_request(std::move(request));
}

int StorageWorker::event_fd() const noexcept { return impl_->events.wait_fd(); }

bool StorageWorker::pop_event(StorageEvent& out) { return impl_->events.pop(out); }

StorageStats StorageWorker::stats() const { return impl_->counters.snapshot(); }

std::optional<SessionId> StorageWorker::open_session() const {
    const SessionId id = impl_->recorder.open_session_id();
    if (id == 0) return std::nullopt;
    return id;
}

bool StorageWorker::wait_idle(std::chrono::milliseconds timeout) const {
    std::unique_lock<std::mutex> lock(impl_->inbox_mutex);
    return impl_->became_idle.wait_for(lock, timeout, [this] { return impl_->idle; });
}

}  // namespace emask::firmware::daemon
