// Self-tests of the wire formats compiled into this binary, run by
// `emask protocol selftest`: one function per format, each returning a small
// result. To add a format, write selftest_FORMAT() in its own
// protocol_selftest_FORMAT.cpp and list it in format_selftests()
// (protocol_command.cpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace emask::host {

struct SelftestOptions {
    std::size_t iterations = 1000;  // randomized messages per message type and report size
    std::uint32_t seed = 1;
};

struct SelftestResult {
    static constexpr std::size_t kMaxReported = 10;

    std::string format;                // "HID", printed before every summary line
    std::vector<std::string> summary;  // honest counts, one line each
    std::size_t failure_count = 0;
    std::vector<std::string> failures;  // the first kMaxReported failures

    bool ok() const noexcept { return failure_count == 0; }
    void fail(std::string message) {
        if (failures.size() < kMaxReported) failures.push_back(std::move(message));
        ++failure_count;
    }
};

using SelftestFn = SelftestResult (*)(const SelftestOptions&);

struct FormatSelftest {
    const char* name;  // "hid", "canopen", "modbus"
    SelftestFn run;
};

// Every format compiled in, in the order they run.
std::span<const FormatSelftest> format_selftests();

// USB-HID (docs/protocol.md §1): every report type at both report sizes,
// the typed reply payloads, and random single-byte corruptions.
SelftestResult selftest_hid(const SelftestOptions& options);

}  // namespace emask::host
