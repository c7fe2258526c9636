// Helpers shared by the HidService tests: a service on a FakeHost, report
// kinds of what was sent, and bounded waits.
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <thread>
#include <vector>

#include "daemon/hid/hid_service.hpp"
#include "emask/protocol/hid/command.hpp"
#include "emask/protocol/hid/report.hpp"
#include "fake_hid_endpoint.hpp"

namespace emask::firmware::daemon::testing {

namespace hid = protocol::hid;

struct ServiceOnFakeHost {
    std::shared_ptr<FakeHost> host = std::make_shared<FakeHost>();
    std::unique_ptr<HidService> service;

    explicit ServiceOnFakeHost(HidServiceOptions options = {},
                               hid::ReportSize size = hid::ReportSize::kFullSpeed,
                               std::function<void(FakeHost&)> before_start = {}) {
        if (before_start) before_start(*host);
        service = HidService::start(std::make_unique<FakeHidEndpoint>(host, size), std::move(options));
    }
};

inline std::uint8_t id_of(const SentReport& report) { return report.bytes.empty() ? 0 : report.bytes[0]; }

inline std::size_t count_id(const std::vector<SentReport>& sent, hid::ReportId id) {
    std::size_t n = 0;
    for (const SentReport& r : sent) n += id_of(r) == static_cast<std::uint8_t>(id) ? 1 : 0;
    return n;
}

inline std::vector<SentReport> only(const std::vector<SentReport>& sent, hid::ReportId id) {
    std::vector<SentReport> out;
    for (const SentReport& r : sent) {
        if (id_of(r) == static_cast<std::uint8_t>(id)) out.push_back(r);
    }
    return out;
}

// Polls `done` every millisecond for at most `timeout`.
inline bool eventually(const std::function<bool()>& done,
                       std::chrono::milliseconds timeout = std::chrono::milliseconds{2000}) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
        if (done()) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds{1});
    }
    return done();
}

// A valid command report of N bytes, built with the protocol's encoder (the
// service under test is the decoder side).
inline std::vector<std::uint8_t> command_report(const hid::Command& command,
                                                hid::ReportSize size = hid::ReportSize::kFullSpeed) {
    std::vector<std::uint8_t> report(hid::report_bytes(size));
    EXPECT_TRUE(hid::encode(command, report).ok());
    return report;
}

inline hid::FrameHeader frame_header(std::uint32_t seq, std::uint64_t mid_exposure_us = 1000) {
    hid::FrameHeader h;
    h.frame_seq = seq;
    h.timestamp_us = mid_exposure_us;
    h.exposure_us = 2000;
    h.width_px = 1280;
    h.height_px = 1024;
    return h;
}

inline std::vector<hid::SpotRecord> spots(std::size_t count) {
    std::vector<hid::SpotRecord> out(count);
    for (std::size_t i = 0; i < count; ++i) {
        out[i].id = static_cast<std::uint16_t>(i + 1);
        out[i].x_q10_px = static_cast<std::int32_t>(i * 1024);
        out[i].y_q10_px = -static_cast<std::int32_t>(i * 512);
        out[i].intensity_dn = static_cast<std::uint32_t>(1000 + i);
    }
    return out;
}

}  // namespace emask::firmware::daemon::testing
