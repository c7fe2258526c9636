#include "emask/protocol/hid/status.hpp"

#include <array>

#include "emask/protocol/hid/capacity.hpp"
#include "wire.hpp"

namespace emask::protocol::hid {
namespace {

using detail::get;
using detail::put;

// Offsets (docs/protocol.md §1.5).
constexpr std::size_t kState = 1;
constexpr std::size_t kProgress = 2;
constexpr std::size_t kFaultBits = 4;
constexpr std::size_t kTimestamp = 8;
constexpr std::size_t kSessionId = 16;
constexpr std::size_t kFrames = 20;
constexpr std::size_t kDroppedFrames = 24;
constexpr std::size_t kUndelivered = 28;
static_assert(kUndelivered + 4 == kStatusBytes);

constexpr std::uint16_t kMaxPermille = 1000;

constexpr std::array<const char*, 12> kFaultNames{
    "estop",        "drive_fault",  "drive_heartbeat", "light_fault",  "light_overtemp", "light_timeout",
    "camera_fault", "camera_stall", "storage_fault",   "config_fault", "hid_overflow",   "tracker_overflow",
};
static_assert(fault::kAll == (1U << kFaultNames.size()) - 1);

}  // namespace

const char* to_string(DaemonState state) noexcept {
    switch (state) {
        case DaemonState::kBoot: return "boot";
        case DaemonState::kIdle: return "idle";
        case DaemonState::kHoming: return "homing";
        case DaemonState::kScanning: return "scanning";
        case DaemonState::kTracking: return "tracking";
        case DaemonState::kFault: return "fault";
        case DaemonState::kEstop: return "estop";
    }
    return "unknown";
}

const char* fault_bit_name(unsigned bit) noexcept {
    return bit < kFaultNames.size() ? kFaultNames[bit] : nullptr;
}

Result<Status> decode_status(ByteSpan report) {
    const auto size = detail::check_report(report, ReportId::kStatus, "Status", "Status.report_id");
    if (!size) return size.error();

    if (report[kState] > kMaxDaemonState) return fail(ErrorCode::kFieldOutOfRange, "Status.state", kState);
    Status s;
    s.state = static_cast<DaemonState>(report[kState]);
    s.progress_permille = get<std::uint16_t>(report, kProgress);
    if (s.progress_permille > kMaxPermille) {
        return fail(ErrorCode::kFieldOutOfRange, "Status.progress_permille", kProgress);
    }
    s.fault_bits = get<std::uint32_t>(report, kFaultBits);
    if (s.fault_bits & ~fault::kAll) return fail(ErrorCode::kBadMagic, "Status.fault_bits", kFaultBits);
    s.timestamp_us = get<std::uint64_t>(report, kTimestamp);
    s.session_id = get<std::uint32_t>(report, kSessionId);
    s.frame_count = get<std::uint32_t>(report, kFrames);
    s.dropped_frame_count = get<std::uint32_t>(report, kDroppedFrames);
    s.undelivered_report_count = get<std::uint32_t>(report, kUndelivered);

    const std::size_t pad = detail::first_nonzero(report, kStatusBytes);
    if (pad != report.size()) return fail(ErrorCode::kBadMagic, "Status.padding", pad);
    return s;
}

Result<std::size_t> encode(const Status& s, MutableByteSpan report) {
    const auto size = detail::begin_report(report, ReportId::kStatus, "Status");
    if (!size) return size.error();

    const auto state = static_cast<std::uint8_t>(s.state);
    if (state > kMaxDaemonState) return fail(ErrorCode::kFieldOutOfRange, "Status.state", kState);
    if (s.progress_permille > kMaxPermille) {
        return fail(ErrorCode::kFieldOutOfRange, "Status.progress_permille", kProgress);
    }
    if (s.fault_bits & ~fault::kAll) return fail(ErrorCode::kBadMagic, "Status.fault_bits", kFaultBits);

    report[kState] = state;
    put<std::uint16_t>(report, kProgress, s.progress_permille);
    put<std::uint32_t>(report, kFaultBits, s.fault_bits);
    put<std::uint64_t>(report, kTimestamp, s.timestamp_us);
    put<std::uint32_t>(report, kSessionId, s.session_id);
    put<std::uint32_t>(report, kFrames, s.frame_count);
    put<std::uint32_t>(report, kDroppedFrames, s.dropped_frame_count);
    put<std::uint32_t>(report, kUndelivered, s.undelivered_report_count);
    return report.size();
}

}  // namespace emask::protocol::hid
