// USB-HID report identity and sizes, and the one table the report descriptor
// is generated from (see descriptor.hpp and docs/protocol.md §1).
//
// Every report is numbered: byte 0 is the Report ID. A report is exactly N
// bytes including that byte, N = 64 on a full-speed link or 1024 on a
// high-speed link (the f_hid gadget's report_length = wMaxPacketSize). The
// layout rules are the same at both sizes; only the number of records that
// fit changes.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

#include "emask/protocol/bytes.hpp"
#include "emask/protocol/error.hpp"

namespace emask::protocol::hid {

// Bumped on any incompatible change to a layout in docs/protocol.md. The
// Reply header and the get-info payload are frozen across versions so that
// any host can read the version of any device.
inline constexpr std::uint16_t kProtocolVersion = 1;

// pid.codes (open-source hardware) vendor id. PID 0xE4A5 is our choice and
// must be registered with pid.codes before the appliance ships.
inline constexpr std::uint16_t kUsbVendorId = 0x1209;
inline constexpr std::uint16_t kUsbProductId = 0xE4A5;

// Vendor-defined usage page and the usage of the one Application collection.
inline constexpr std::uint16_t kUsagePage = 0xFF00;
inline constexpr std::uint8_t kApplicationUsage = 0x01;

// The report length N in bytes, including the Report ID byte.
enum class ReportSize : std::uint16_t {
    kFullSpeed = 64,
    kHighSpeed = 1024,
};

inline constexpr std::array<ReportSize, 2> kReportSizes{ReportSize::kFullSpeed, ReportSize::kHighSpeed};

constexpr std::size_t report_bytes(ReportSize size) noexcept { return static_cast<std::size_t>(size); }

// The ReportSize whose N equals `length`, or nullopt for any other length.
constexpr std::optional<ReportSize> report_size_for_length(std::size_t length) noexcept {
    for (ReportSize s : kReportSizes) {
        if (report_bytes(s) == length) return s;
    }
    return std::nullopt;
}

enum class ReportId : std::uint8_t {
    kCentroidFrame = 0x01,  // input: tracked spots of one camera frame (or one part of it)
    kStatus = 0x02,         // input: daemon state, faults and counters
    kReply = 0x03,          // input: answer to one Command
    kBlobChunk = 0x04,      // input: a slice of a fetched file
    kCommand = 0x10,        // output: one request from the host
};

enum class Direction : std::uint8_t {
    kInput,   // device to host (interrupt IN)
    kOutput,  // host to device (interrupt OUT)
};

struct ReportSpec {
    ReportId id;
    Direction direction;
    std::uint8_t usage;  // vendor usage on page kUsagePage
    const char* name;
};

// The single source of truth for the report descriptor. Order is the order in
// the descriptor.
inline constexpr std::array<ReportSpec, 5> kReportSpecs{{
    {ReportId::kCentroidFrame, Direction::kInput, 0x11, "CentroidFrame"},
    {ReportId::kStatus, Direction::kInput, 0x12, "Status"},
    {ReportId::kReply, Direction::kInput, 0x13, "Reply"},
    {ReportId::kBlobChunk, Direction::kInput, 0x14, "BlobChunk"},
    {ReportId::kCommand, Direction::kOutput, 0x20, "Command"},
}};

// The spec of report id `id`, or nullptr if this protocol version does not
// define it.
constexpr const ReportSpec* find_report_spec(std::uint8_t id) noexcept {
    for (const ReportSpec& spec : kReportSpecs) {
        if (static_cast<std::uint8_t>(spec.id) == id) return &spec;
    }
    return nullptr;
}

// The Report ID of a received report, without decoding the rest.
// Errors: kWrongLength ("Report", offset = length) unless the length is
// exactly 64 or 1024; kUnknownReport ("Report.id", offset 0) for an id not in
// kReportSpecs.
Result<ReportId> peek_report_id(ByteSpan report);

}  // namespace emask::protocol::hid
