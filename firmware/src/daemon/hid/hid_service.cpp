// HidService: construction, shutdown and the calls other threads make. The
// HID thread itself is in hid_service_loop.cpp.
#include "daemon/hid/hid_service.hpp"

#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <limits>
#include <utility>

#include "daemon/common/log.hpp"
#include "emask/protocol/hid/capacity.hpp"

namespace emask::firmware::daemon {

namespace hid = protocol::hid;

namespace {

// A zero period would make the loop spin, and a negative send timeout would
// block the HID thread (and its shutdown) for as long as the host stays away.
HidServiceOptions sanitized(HidServiceOptions options) {
    options.status_period = std::max(options.status_period, std::chrono::milliseconds{1});
    options.send_timeout_ms = std::max<std::int32_t>(options.send_timeout_ms, 0);
    return options;
}

}  // namespace

std::uint64_t HidServiceStats::undelivered() const noexcept {
    return replies_not_delivered + replies_refused + status_not_delivered + frame_reports_not_delivered +
           blob_chunks_not_delivered;
}

std::unique_ptr<HidService> HidService::start(std::unique_ptr<drivers::HidEndpoint> endpoint,
                                              HidServiceOptions options) {
    if (!endpoint) {
        log_error("hid_service_start_failed", {{"why", "no HID endpoint"}});
        return nullptr;
    }
    if (endpoint->side() != drivers::HidSide::kDevice) {
        log_error("hid_service_start_failed",
                  {{"url", endpoint->url()},
                   {"why", "the HID endpoint is host-side; emaskd needs the device side"}});
        return nullptr;
    }
    return std::unique_ptr<HidService>(new HidService(std::move(endpoint), std::move(options)));
}

HidService::HidService(std::unique_ptr<drivers::HidEndpoint> endpoint, HidServiceOptions options)
    : endpoint_(std::move(endpoint)),
      options_(sanitized(std::move(options))),
      size_(endpoint_->report_size()),
      n_(hid::report_bytes(size_)),
      commands_(options_.command_queue),
      replies_(options_.reply_queue),
      blobs_(options_.blob_queue_reports),
      frames_(options_.frame_queue_reports, size_),
      link_(endpoint_->state()),
      wake_(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)),
      rx_(n_ + 1),
      tx_(n_) {
    stats_.link = link_.load();
    thread_ = std::thread([this] { run(); });
}

HidService::~HidService() {
    stop_.store(true);
    const std::uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = ::write(wake_.get(), &one, sizeof one);
    // Wake the storage thread if it waits for room: nothing more will be sent.
    replies_.close();
    blobs_.close();
    commands_.close();
    if (thread_.joinable()) thread_.join();
}

hid::ReportSize HidService::report_size() const noexcept { return size_; }

int HidService::command_fd() const noexcept { return commands_.wait_fd(); }

bool HidService::pop_command(hid::Command& out) { return commands_.try_pop(out); }

bool HidService::post_reply(const hid::Reply& reply) {
    if (reply.payload_length > hid::reply_payload_capacity(size_)) {
        replies_invalid_at_post_.fetch_add(1);
        replies_refused_.fetch_add(1);
        log_error("hid_reply_invalid",
                  {{"request_id", static_cast<unsigned>(reply.request_id)},
                   {"opcode", hid::to_string(reply.opcode)},
                   {"payload_bytes", static_cast<unsigned>(reply.payload_length)},
                   {"capacity", static_cast<unsigned long>(hid::reply_payload_capacity(size_))}});
        return false;
    }
    if (replies_.try_push(reply)) return true;
    replies_refused_.fetch_add(1);
    return false;
}

bool HidService::send_reply_wait(const hid::Reply& reply, std::chrono::milliseconds timeout) {
    if (reply.payload_length > hid::reply_payload_capacity(size_))
        return post_reply(reply);  // refused, logged
    if (stop_.load()) return false;
    if (replies_.push_for(reply, timeout)) return true;
    replies_refused_.fetch_add(1);
    return false;
}

bool HidService::send_blob_chunk(const hid::BlobChunk& chunk, std::chrono::milliseconds timeout) {
    if (chunk.length > hid::blob_data_capacity(size_)) {
        blob_chunks_refused_.fetch_add(1);
        log_error("hid_blob_chunk_invalid",
                  {{"blob_id", static_cast<unsigned>(chunk.blob_id)},
                   {"length", static_cast<unsigned>(chunk.length)},
                   {"capacity", static_cast<unsigned long>(hid::blob_data_capacity(size_))}});
        return false;
    }
    if (!stop_.load() && blobs_.push_for(chunk, timeout)) return true;
    blob_chunks_refused_.fetch_add(1);
    return false;
}

void HidService::publish_status(const hid::Status& status, bool send_now) {
    {
        std::lock_guard<std::mutex> lock(status_mutex_);
        latest_status_ = status;
    }
    if (send_now) {
        status_forced_.store(true);
        const std::uint64_t one = 1;
        [[maybe_unused]] const ssize_t n = ::write(wake_.get(), &one, sizeof one);
    }
}

bool HidService::post_frame(const hid::FrameHeader& header, std::span<const hid::SpotRecord> spots,
                            drivers::MonotonicUs dequeued_us, drivers::MonotonicUs tracked_us) {
    switch (frames_.post(header, spots, dequeued_us, tracked_us)) {
        case FrameReportRing::PostResult::kQueued: frames_posted_.fetch_add(1); return true;
        case FrameReportRing::PostResult::kFull: break;
        case FrameReportRing::PostResult::kOversized: frames_oversized_.fetch_add(1); break;
        case FrameReportRing::PostResult::kInvalid: frames_invalid_.fetch_add(1); break;
    }
    frames_refused_.fetch_add(1);
    return false;
}

HidServiceStats HidService::stats() const {
    HidServiceStats s;
    {
        std::lock_guard<std::mutex> lock(stats_mutex_);
        s = stats_;
    }
    s.replies_refused = replies_refused_.load();
    s.replies_invalid += replies_invalid_at_post_.load();
    s.frames_posted = frames_posted_.load();
    s.frames_refused = frames_refused_.load();
    s.frames_oversized = frames_oversized_.load();
    s.frames_invalid = frames_invalid_.load();
    s.blob_chunks_refused = blob_chunks_refused_.load();
    s.link = link_.load();
    return s;
}

drivers::HidLinkState HidService::link_state() const noexcept { return link_.load(); }

}  // namespace emask::firmware::daemon
