// The HID report descriptor, generated at compile time from kReportSpecs so
// that it cannot drift from the report structs (docs/protocol.md §1.2).
#pragma once

#include <cstdint>
#include <span>

#include "emask/protocol/hid/report.hpp"

namespace emask::protocol::hid {

// The descriptor for reports of `size` bytes: Usage Page 0xFF00, Usage 0x01,
// one Application collection, Logical 0..255, Report Size 8, and per report
// Report ID, Usage, Report Count N-1 and Input or Output (Data,Var,Abs).
// The span refers to static storage. Never fails.
std::span<const std::uint8_t> report_descriptor(ReportSize size) noexcept;

}  // namespace emask::protocol::hid
