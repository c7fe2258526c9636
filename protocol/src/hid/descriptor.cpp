#include "emask/protocol/hid/descriptor.hpp"

#include <array>
#include <cstddef>

namespace emask::protocol::hid {
namespace {

// HID 1.11 §6.2.2 short items: prefix = tag << 4 | type << 2 | size code.
constexpr std::uint8_t kMain = 0, kGlobal = 1, kLocal = 2;
constexpr std::uint8_t kTagInput = 0x8, kTagOutput = 0x9, kTagCollection = 0xA, kTagEndCollection = 0xC;
constexpr std::uint8_t kTagUsagePage = 0x0, kTagLogicalMin = 0x1, kTagLogicalMax = 0x2, kTagReportSize = 0x7,
                       kTagReportId = 0x8, kTagReportCount = 0x9;
constexpr std::uint8_t kTagUsage = 0x0;
constexpr std::uint8_t kCollectionApplication = 0x01;
constexpr std::uint8_t kDataVarAbs = 0x02;

// Room for the largest descriptor (checked below).
constexpr std::size_t kMaxDescriptorBytes = 96;

struct Descriptor {
    std::array<std::uint8_t, kMaxDescriptorBytes> bytes{};
    std::size_t size = 0;

    constexpr void raw(std::uint8_t b) { bytes[size++] = b; }

    // An item with `data_bytes` of little-endian data (0, 1 or 2 bytes).
    constexpr void item(std::uint8_t type, std::uint8_t tag, std::uint32_t data, std::size_t data_bytes) {
        raw(static_cast<std::uint8_t>(tag << 4 | type << 2 | data_bytes));
        for (std::size_t i = 0; i < data_bytes; ++i) raw(static_cast<std::uint8_t>(data >> (8 * i)));
    }

    // Unsigned data in the fewest bytes that keep it positive: item data is
    // signed for Logical Minimum/Maximum, so 255 needs two bytes.
    constexpr void item_unsigned(std::uint8_t type, std::uint8_t tag, std::uint32_t data) {
        item(type, tag, data, data < 0x80 ? 1 : 2);
    }
};

constexpr Descriptor build(ReportSize size) {
    Descriptor d;
    d.item(kGlobal, kTagUsagePage, kUsagePage, 2);
    d.item(kLocal, kTagUsage, kApplicationUsage, 1);
    d.item(kMain, kTagCollection, kCollectionApplication, 1);
    // Every report is an opaque byte buffer: 8-bit fields, 0..255.
    d.item(kGlobal, kTagLogicalMin, 0, 1);
    d.item_unsigned(kGlobal, kTagLogicalMax, 255);
    d.item(kGlobal, kTagReportSize, 8, 1);
    for (const ReportSpec& spec : kReportSpecs) {
        d.item(kGlobal, kTagReportId, static_cast<std::uint8_t>(spec.id), 1);
        d.item(kLocal, kTagUsage, spec.usage, 1);
        // N - 1 data bytes: the Report ID byte makes the report N bytes long.
        const auto count = static_cast<std::uint32_t>(report_bytes(size) - 1);
        d.item(kGlobal, kTagReportCount, count, count <= 0xFF ? 1 : 2);
        d.item(kMain, spec.direction == Direction::kInput ? kTagInput : kTagOutput, kDataVarAbs, 1);
    }
    d.item(kMain, kTagEndCollection, 0, 0);
    return d;
}

constexpr Descriptor kFullSpeed = build(ReportSize::kFullSpeed);
constexpr Descriptor kHighSpeed = build(ReportSize::kHighSpeed);
static_assert(kFullSpeed.size == 55);
static_assert(kHighSpeed.size == 60);

}  // namespace

std::span<const std::uint8_t> report_descriptor(ReportSize size) noexcept {
    const Descriptor& d = size == ReportSize::kHighSpeed ? kHighSpeed : kFullSpeed;
    return {d.bytes.data(), d.size};
}

}  // namespace emask::protocol::hid
