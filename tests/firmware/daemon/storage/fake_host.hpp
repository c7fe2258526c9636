// A HostReplySink for the storage worker tests: every Reply and BlobChunk is
// encoded to report bytes and decoded back with the protocol codecs (so what
// is captured is what a host would see), and the test can hold the worker
// inside a send (to fill its queues) or make the host stop reading.
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <limits>
#include <mutex>
#include <vector>

#include "daemon/common/sinks.hpp"
#include "emask/protocol/hid/blob_chunk.hpp"
#include "emask/protocol/hid/reply.hpp"

namespace emask::firmware::daemon::test {

namespace hid = protocol::hid;
using namespace std::chrono_literals;

class FakeHost final : public HostReplySink {
public:
    explicit FakeHost(hid::ReportSize size) : size_(size) {}

    hid::ReportSize report_size() const noexcept override { return size_; }

    bool send_reply_wait(const hid::Reply& reply, std::chrono::milliseconds /*timeout*/) override {
        std::unique_lock<std::mutex> lock(mutex_);
        wait_while_held(lock, hold_replies_);
        if (refuse_replies_) return false;
        std::array<std::uint8_t, 1024> report{};
        auto n = hid::encode(reply, std::span<std::uint8_t>(report.data(), hid::report_bytes(size_)));
        EXPECT_TRUE(n) << n.error().message();
        auto back = hid::decode_reply(protocol::ByteSpan(report.data(), hid::report_bytes(size_)));
        EXPECT_TRUE(back) << back.error().message();
        if (back) replies_.push_back(*back);
        changed_.notify_all();
        return true;
    }

    bool send_blob_chunk(const hid::BlobChunk& chunk, std::chrono::milliseconds /*timeout*/) override {
        std::unique_lock<std::mutex> lock(mutex_);
        bool hold = chunks_.size() == hold_chunk_index_;
        wait_while_held(lock, hold);
        if (chunks_.size() >= accept_chunks_) {
            ++chunks_refused_;
            return false;
        }
        std::array<std::uint8_t, 1024> report{};
        auto n = hid::encode(chunk, std::span<std::uint8_t>(report.data(), hid::report_bytes(size_)));
        EXPECT_TRUE(n) << n.error().message();
        auto back = hid::decode_blob_chunk(protocol::ByteSpan(report.data(), hid::report_bytes(size_)));
        EXPECT_TRUE(back) << back.error().message();
        if (back) chunks_.push_back(*back);
        changed_.notify_all();
        return true;
    }

    // ---- test controls ----
    void hold_replies() {
        std::lock_guard<std::mutex> lock(mutex_);
        hold_replies_ = true;
    }
    // The worker blocks when it sends chunk number `index` (0-based count of accepted chunks).
    void hold_at_chunk(std::size_t index) {
        std::lock_guard<std::mutex> lock(mutex_);
        hold_chunk_index_ = index;
    }
    void release() {
        std::lock_guard<std::mutex> lock(mutex_);
        hold_replies_ = false;
        hold_chunk_index_ = kNever;
        release_ = true;
        changed_.notify_all();
    }
    // Releases the held send and holds again at chunk `index`, in one step
    // (the worker may not slip past `index` in between).
    void release_then_hold_at(std::size_t index) {
        std::lock_guard<std::mutex> lock(mutex_);
        hold_replies_ = false;
        hold_chunk_index_ = index;
        release_ = true;
        changed_.notify_all();
    }
    // Waits until the worker has entered its `nth` held send (1-based) and is blocked in it.
    bool wait_held(std::size_t nth = 1, std::chrono::milliseconds timeout = 2s) {
        std::unique_lock<std::mutex> lock(mutex_);
        return changed_.wait_for(lock, timeout, [&] { return holding_ && holds_entered_ >= nth; });
    }
    void accept_only(std::size_t chunks) {
        std::lock_guard<std::mutex> lock(mutex_);
        accept_chunks_ = chunks;
    }
    void refuse_replies(bool refuse) {
        std::lock_guard<std::mutex> lock(mutex_);
        refuse_replies_ = refuse;
    }
    bool wait_replies(std::size_t n, std::chrono::milliseconds timeout = 2s) {
        std::unique_lock<std::mutex> lock(mutex_);
        return changed_.wait_for(lock, timeout, [&] { return replies_.size() >= n; });
    }
    std::vector<hid::Reply> replies() const {
        std::lock_guard<std::mutex> lock(mutex_);
        return replies_;
    }
    std::vector<hid::BlobChunk> chunks() const {
        std::lock_guard<std::mutex> lock(mutex_);
        return chunks_;
    }
    std::size_t chunks_refused() const {
        std::lock_guard<std::mutex> lock(mutex_);
        return chunks_refused_;
    }
    void clear() {
        std::lock_guard<std::mutex> lock(mutex_);
        replies_.clear();
        chunks_.clear();
    }

private:
    static constexpr std::size_t kNever = std::numeric_limits<std::size_t>::max();

    void wait_while_held(std::unique_lock<std::mutex>& lock, bool hold) {
        if (!hold) return;
        holding_ = true;
        ++holds_entered_;
        release_ = false;
        changed_.notify_all();
        changed_.wait(lock, [this] { return release_; });
        holding_ = false;
    }

    const hid::ReportSize size_;
    mutable std::mutex mutex_;
    std::condition_variable changed_;
    bool hold_replies_ = false;
    std::size_t hold_chunk_index_ = kNever;
    bool holding_ = false;
    std::size_t holds_entered_ = 0;
    bool release_ = false;
    bool refuse_replies_ = false;
    std::size_t accept_chunks_ = kNever;
    std::size_t chunks_refused_ = 0;
    std::vector<hid::Reply> replies_;
    std::vector<hid::BlobChunk> chunks_;
};

}  // namespace emask::firmware::daemon::test
