// The HID thread: one round = wait, receive commands, then send in priority
// order (replies, Status, frame reports, blob chunks). Every wait is bounded,
// so the thread notices stop, a forced Status and the link coming back.
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <exception>
#include <limits>
#include <variant>

#include "daemon/common/log.hpp"
#include "daemon/hid/command_intake.hpp"
#include "daemon/hid/hid_service.hpp"

namespace emask::firmware::daemon {

namespace hid = protocol::hid;
using drivers::HidLinkState;
using drivers::StatusCode;

namespace {

// Reports of one kind sent per round before the loop looks for commands and
// higher-priority reports again.
constexpr int kBurstReports = 8;
// Commands taken per round (f_hid queues 4 OUT requests; a few more is headroom).
constexpr int kCommandsPerRound = 16;
// A reply gets kReplyTries tries kReplyRetryGap apart (~100 ms) before it is dropped.
constexpr int kReplyTries = 3;
constexpr std::chrono::milliseconds kReplyRetryGap{50};
// While the link is down: how long a round waits before the endpoint looks
// for the host again (it reopens the node by itself, rate-limited).
constexpr std::chrono::milliseconds kLinkDownBackoff{20};
// With no descriptor to poll (a backend that hides it), commands are looked
// for this often.
constexpr std::chrono::milliseconds kNoFdReceiveSlice{5};
// The longest idle wait, so the link state is looked at now and then.
constexpr std::chrono::milliseconds kMaxIdleWait{100};

std::uint32_t saturate_u32(std::uint64_t value) noexcept {
    return value > std::numeric_limits<std::uint32_t>::max() ? std::numeric_limits<std::uint32_t>::max()
                                                             : static_cast<std::uint32_t>(value);
}

void drain_eventfd(int fd) noexcept {
    std::uint64_t count = 0;
    [[maybe_unused]] const ssize_t n = ::read(fd, &count, sizeof count);
}

}  // namespace

void HidService::run() noexcept {
    try {
        next_status_at_ = Clock::now();  // the host learns the state at once
        while (!stop_.load()) run_round();
    } catch (const std::exception& e) {
        log_error("hid_service_failed", {{"url", endpoint_->url()}, {"what", e.what()}});
    } catch (...) {
        log_error("hid_service_failed", {{"url", endpoint_->url()}, {"what", "unknown exception"}});
    }
}

void HidService::run_round() {
    wait_for_work(Clock::now());
    if (stop_.load()) return;
    receive_commands();
    send_replies();
    if (stop_.load()) return;
    send_status_if_due();
    if (stop_.load()) return;
    if (link_up()) {
        send_frames();
        if (stop_.load()) return;
        send_blobs();
    }
    // Checked again: a send above may have found the host gone.
    if (!link_up()) drop_while_link_down();
    publish_endpoint_stats();
}

bool HidService::link_up() const noexcept { return link_.load() == HidLinkState::kUp; }

bool HidService::reply_waiting_to_send() const {
    if (reply_in_flight_) return Clock::now() >= reply_retry_at_;
    return replies_.size() > 0;
}

bool HidService::status_due(Clock::time_point now) const noexcept {
    return status_forced_.load() || now >= next_status_at_;
}

bool HidService::should_yield_to_higher_priority() const {
    return reply_waiting_to_send() || status_due(Clock::now());
}

void HidService::wait_for_work(Clock::time_point now) {
    const bool up = link_up();
    const bool work_now =
        status_due(now) || reply_waiting_to_send() || (up && (!frames_.empty() || blobs_.size() > 0));

    std::chrono::milliseconds timeout{0};
    if (!work_now) {
        Clock::time_point until = std::min(next_status_at_, now + kMaxIdleWait);
        if (reply_in_flight_) until = std::min(until, reply_retry_at_);
        // Round up, so the wait does not end just before the deadline and spin.
        timeout = std::chrono::ceil<std::chrono::milliseconds>(until - now);
        if (timeout.count() < 0) timeout = std::chrono::milliseconds{0};
    }

    std::array<pollfd, 5> fds{};
    std::size_t count = 0;
    fds[count++] = {wake_.get(), POLLIN, 0};
    // A reply waiting for its next try keeps the queue readable: leave it out.
    if (!reply_in_flight_) fds[count++] = {replies_.wait_fd(), POLLIN, 0};
    const int endpoint_fd = up ? endpoint_->fd() : -1;
    if (up) {
        // While the link is down, frames and chunks are dropped once per
        // back-off, not woken for one by one.
        fds[count++] = {frames_.wait_fd(), POLLIN, 0};
        fds[count++] = {blobs_.wait_fd(), POLLIN, 0};
        if (endpoint_fd >= 0) fds[count++] = {endpoint_fd, POLLIN, 0};
    }
    if (endpoint_fd < 0) timeout = std::min(timeout, up ? kNoFdReceiveSlice : kLinkDownBackoff);

    [[maybe_unused]] const int ready = ::poll(fds.data(), count, static_cast<int>(timeout.count()));
    if (fds[0].revents & POLLIN) drain_eventfd(wake_.get());
    // Cleared before the ring is looked at, so a frame posted after that look wakes the next poll.
    frames_.clear_wake();
}

void HidService::receive_commands() {
    for (int i = 0; i < kCommandsPerRound; ++i) {
        // A report of the wrong length may be shorter than the echoed bytes:
        // they then read as zero, not as the previous report's.
        std::fill_n(rx_.begin(), 4, std::uint8_t{0});
        const drivers::Expected<std::size_t> got = endpoint_->receive(rx_, 0);
        note_link_state();
        if (got) {
            take_command_report({rx_.data(), *got});
            continue;
        }
        const StatusCode code = got.status().code();
        if (code == StatusCode::kTimeout) return;
        if (code == StatusCode::kProtocol) {
            // A report of another length (the endpoint counted it): still a
            // command the host is waiting on, so it gets kMalformed.
            take_command_report(rx_);
            continue;
        }
        if (code != StatusCode::kDisconnected) {
            log_warning("hid_receive_failed", {{"url", endpoint_->url()}, {"why", got.status().message()}});
        }
        return;
    }
}

void HidService::take_command_report(std::span<const std::uint8_t> report) {
    {
        std::lock_guard<std::mutex> lock(stats_mutex_);
        ++stats_.commands_received;
    }
    CommandIntake intake = take_command(report);
    if (auto* refused = std::get_if<RefusedCommand>(&intake)) {
        {
            std::lock_guard<std::mutex> lock(stats_mutex_);
            ++stats_.commands_malformed;
        }
        log_warning("hid_command_refused", {{"request_id", static_cast<unsigned>(refused->reply.request_id)},
                                            {"opcode", static_cast<unsigned>(refused->reply.opcode)},
                                            {"result", hid::to_string(refused->reply.result)},
                                            {"why", refused->error.message()}});
        queue_own_reply(refused->reply);
        return;
    }
    const hid::Command& command = std::get<hid::Command>(intake);
    if (commands_.try_push(command)) return;
    {
        std::lock_guard<std::mutex> lock(stats_mutex_);
        ++stats_.commands_refused;
    }
    log_warning("hid_command_refused", {{"request_id", static_cast<unsigned>(command.request_id)},
                                        {"opcode", hid::to_string(hid::opcode_of(command.args))},
                                        {"result", "busy"},
                                        {"why", "command queue full (is the control loop stuck?)"}});
    queue_own_reply(make_busy_reply(command));
}

void HidService::queue_own_reply(const hid::Reply& reply) {
    if (replies_.try_push(reply)) return;
    replies_refused_.fetch_add(1);
    log_warning("hid_reply_refused", {{"request_id", static_cast<unsigned>(reply.request_id)},
                                      {"result", hid::to_string(reply.result)},
                                      {"why", "reply queue full"}});
}

void HidService::send_replies() {
    for (int sent = 0; sent < kBurstReports && !stop_.load(); ++sent) {
        if (reply_in_flight_) {
            if (Clock::now() < reply_retry_at_) return;
        } else {
            if (!replies_.try_pop(reply_)) return;
            reply_tries_ = 0;
        }
        reply_in_flight_ = false;
        if (!hid::encode(reply_, tx_)) {
            {
                std::lock_guard<std::mutex> lock(stats_mutex_);
                ++stats_.replies_not_delivered;
                ++stats_.replies_invalid;
            }
            log_error("hid_reply_invalid", {{"request_id", static_cast<unsigned>(reply_.request_id)},
                                            {"why", hid::encode(reply_, tx_).error().message()}});
            continue;
        }
        const drivers::Status status = send_report(tx_);
        ++reply_tries_;
        if (status.is_ok()) {
            std::lock_guard<std::mutex> lock(stats_mutex_);
            ++stats_.replies_sent;
            continue;
        }
        if (reply_tries_ < kReplyTries) {
            reply_in_flight_ = true;
            reply_retry_at_ = Clock::now() + kReplyRetryGap;
            return;
        }
        {
            std::lock_guard<std::mutex> lock(stats_mutex_);
            ++stats_.replies_not_delivered;
        }
        log_warning("hid_reply_dropped", {{"request_id", static_cast<unsigned>(reply_.request_id)},
                                          {"opcode", static_cast<unsigned>(reply_.opcode)},
                                          {"tries", kReplyTries},
                                          {"why", status.message()}});
    }
}

void HidService::send_status_if_due() {
    const Clock::time_point now = Clock::now();
    const bool forced = status_forced_.exchange(false);
    if (!forced && now < next_status_at_) return;
    if (!forced || now >= next_status_at_) {
        // Keep the 20 Hz grid, but never send a burst to catch up.
        next_status_at_ += options_.status_period;
        if (next_status_at_ <= now) next_status_at_ = now + options_.status_period;
    }

    hid::Status status;
    {
        std::lock_guard<std::mutex> lock(status_mutex_);
        status = latest_status_;
    }
    status.timestamp_us = drivers::monotonic_now_us();
    status.undelivered_report_count = saturate_u32(stats().undelivered());

    const protocol::Result<std::size_t> encoded = hid::encode(status, tx_);
    if (!encoded) {
        {
            std::lock_guard<std::mutex> lock(stats_mutex_);
            ++stats_.status_not_delivered;
        }
        if (!status_invalid_logged_) {
            status_invalid_logged_ = true;
            log_error("hid_status_invalid", {{"why", encoded.error().message()}});
        }
        return;
    }
    const drivers::Status sent = send_report(tx_);
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++(sent.is_ok() ? stats_.status_sent : stats_.status_not_delivered);
}

void HidService::send_frames() {
    for (int burst = 0; burst < kBurstReports && !frames_.empty(); ++burst) {
        if (stop_.load() || !link_up() || should_yield_to_higher_priority()) return;
        FrameReportRing::Slot slot = frames_.front();
        bool delivered = false;
        if (!frame_failed_) delivered = send_report(slot.report).is_ok();
        const drivers::MonotonicUs written_us = drivers::monotonic_now_us();
        frames_.pop_front();
        {
            std::lock_guard<std::mutex> lock(stats_mutex_);
            ++(delivered ? stats_.frame_reports_sent : stats_.frame_reports_not_delivered);
            if (slot.last_part && delivered) ++stats_.frames_written;
        }
        // The host cannot use the rest of a frame one of whose parts it missed.
        frame_failed_ = !delivered && !slot.last_part;
        if (slot.last_part && delivered && options_.frame_written) {
            slot.times.written_us = written_us;
            options_.frame_written(slot.times);
        }
    }
}

void HidService::send_blobs() {
    // Chunks follow their FetchBlobReply, and frames come first.
    if (!frames_.empty() || reply_in_flight_ || replies_.size() > 0) return;
    hid::BlobChunk chunk;
    for (int burst = 0; burst < kBurstReports; ++burst) {
        if (stop_.load() || !link_up() || !frames_.empty() || should_yield_to_higher_priority()) return;
        if (!blobs_.try_pop(chunk)) return;
        bool delivered = false;
        if (hid::encode(chunk, tx_)) {
            delivered = send_report(tx_).is_ok();
        } else {
            log_error("hid_blob_chunk_invalid", {{"blob_id", static_cast<unsigned>(chunk.blob_id)},
                                                 {"offset", static_cast<unsigned long>(chunk.offset)},
                                                 {"why", hid::encode(chunk, tx_).error().message()}});
        }
        std::lock_guard<std::mutex> lock(stats_mutex_);
        ++(delivered ? stats_.blob_chunks_sent : stats_.blob_chunks_not_delivered);
    }
}

void HidService::drop_while_link_down() {
    std::uint64_t frame_reports = 0;
    while (!frames_.empty()) {
        frames_.pop_front();
        ++frame_reports;
    }
    frame_failed_ = false;  // the ring holds whole frames, so none is left half-sent
    std::uint64_t chunks = 0;
    hid::BlobChunk chunk;
    while (blobs_.try_pop(chunk)) ++chunks;
    if (frame_reports == 0 && chunks == 0) return;
    std::lock_guard<std::mutex> lock(stats_mutex_);
    stats_.frame_reports_not_delivered += frame_reports;
    stats_.blob_chunks_not_delivered += chunks;
}

drivers::Status HidService::send_report(std::span<const std::uint8_t> report) {
    drivers::Status status = endpoint_->send(report, options_.send_timeout_ms);
    note_link_state();
    if (status.code() == StatusCode::kInvalidArgument) {
        log_error("hid_send_invalid", {{"url", endpoint_->url()}, {"why", status.message()}});
    }
    return status;
}

void HidService::note_link_state() {
    const HidLinkState now_state = endpoint_->state();
    const HidLinkState before = link_.load();
    if (now_state == before) return;
    link_.store(now_state);
    {
        std::lock_guard<std::mutex> lock(stats_mutex_);
        ++stats_.link_changes;
        stats_.link = now_state;
    }
    if (now_state == HidLinkState::kUp) next_status_at_ = Clock::now();  // tell the returning host at once
    log_info("hid_link", {{"url", endpoint_->url()},
                          {"from", drivers::to_string(before)},
                          {"to", drivers::to_string(now_state)}});
}

void HidService::publish_endpoint_stats() {
    const drivers::HidEndpointStats endpoint = endpoint_->stats();
    std::lock_guard<std::mutex> lock(stats_mutex_);
    stats_.endpoint = endpoint;
    stats_.link = link_.load();
}

}  // namespace emask::firmware::daemon
