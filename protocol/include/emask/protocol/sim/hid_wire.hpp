// The records of a hidsock connection after the Hello/Welcome handshake
// (hello.hpp; service kHid, role kDevice or kHost). Every byte is in
// docs/sim/hid.md.
//
// A hidsock link is a hub (the simulator's VirtualHidLink) with one device
// end (the appliance, emaskd's HidEndpoint) and one host end (the emask CLI's
// HidEndpoint). The hub models the USB interrupt endpoints: it paces reports
// at bInterval, holds the one IN buffer f_hid has in flight, the four OUT
// requests f_hid queues and the 64 reports hidraw keeps per open fd. The
// records exist so that each end can behave exactly like f_hid or hidraw:
//   kConfig     device -> hub, first record: "my reports are N bytes at this speed"
//   kReport     either way: exactly N report bytes, byte 0 the Report ID
//   kCollected  hub -> sender: the bus took your in-flight report; send the next
//   kRead       receiver -> hub: the program read one report (frees a queue slot)
//   kLink       hub -> end: the link changed (peer attached or gone, cable out)
//   kWake       end -> hub, echoed back: makes the end's fd readable again
//
// Every record starts with the same 8 bytes:
//   type u8 | 0 u8 | 0 u16 | generation u32
// The generation is the hub's link generation: bumped on every kLink change.
// Ends stamp their kReport/kRead records with the generation they last saw
// and the hub ignores stale ones, so a report sent just before an unplug can
// never be mistaken for one sent after the replug.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "emask/protocol/bytes.hpp"
#include "emask/protocol/error.hpp"
#include "emask/protocol/hid/report.hpp"

namespace emask::protocol::sim {

enum class HidRecordType : std::uint8_t {
    kConfig = 0x01,
    kReport = 0x02,
    kCollected = 0x03,
    kRead = 0x04,
    kLink = 0x05,
    kWake = 0x06,
};
const char* to_string(HidRecordType type) noexcept;  // "config", "report", ...

// The USB bus speed the device end runs at; it decides bInterval.
enum class HidSpeed : std::uint8_t {
    kFull = 1,  // 12 Mbit/s: wMaxPacketSize <= 64, so N = 64
    kHigh = 2,  // 480 Mbit/s: N = 64 or 1024
};
const char* to_string(HidSpeed speed) noexcept;  // "full", "high"

// The default interrupt interval at each speed, as the issue specifies it for
// the simulator: 1 frame (1 ms) at full speed, 1 microframe (125 us) at high
// speed. (Linux 6.1's f_hid itself uses 10 ms and 1 ms; see docs/sim/hid.md.)
constexpr std::uint32_t default_interval_us(HidSpeed speed) noexcept {
    return speed == HidSpeed::kFull ? 1000U : 125U;
}

// The speed a report size implies when nothing else says: 64 -> full, 1024 -> high.
constexpr HidSpeed speed_for(hid::ReportSize size) noexcept {
    return size == hid::ReportSize::kFullSpeed ? HidSpeed::kFull : HidSpeed::kHigh;
}

enum class HidLinkStatus : std::uint8_t {
    kNoPeer = 0,     // the other end is not connected (no host program / no appliance)
    kUp = 1,         // both ends attached and the cable is in
    kUnplugged = 2,  // fault hid.unplug: the virtual cable is out
};
const char* to_string(HidLinkStatus status) noexcept;  // "no-peer", "up", "unplugged"

inline constexpr std::size_t kHidRecordHeaderBytes = 8;
inline constexpr std::size_t kHidConfigBytes = 12;
inline constexpr std::size_t kHidLinkBytes = 16;
inline constexpr std::size_t kHidSignalBytes = 8;  // kCollected, kRead, kWake
// The largest record: a 1024-byte report.
inline constexpr std::size_t kHidRecordMaxBytes =
    kHidRecordHeaderBytes + hid::report_bytes(hid::ReportSize::kHighSpeed);

constexpr std::size_t hid_report_record_bytes(hid::ReportSize size) noexcept {
    return kHidRecordHeaderBytes + hid::report_bytes(size);
}

struct HidConfig {
    HidSpeed speed = HidSpeed::kHigh;
    hid::ReportSize report_size = hid::ReportSize::kHighSpeed;
};

struct HidLink {
    HidLinkStatus status = HidLinkStatus::kNoPeer;
    // Valid when the hub knows the device's config (always when kUp); a link
    // record without one carries speed 0 and size 0 and has has_config false.
    bool has_config = false;
    HidConfig config;
    std::uint32_t interval_us = 0;  // the hub's bInterval for both directions; 0 without config
};

// One decoded record. `report` views the input bytes (no copy).
struct HidRecord {
    HidRecordType type = HidRecordType::kWake;
    std::uint32_t generation = 0;
    HidConfig config;  // kConfig
    HidLink link;      // kLink
    ByteSpan report;   // kReport: exactly 64 or 1024 bytes
};

// Decodes one record. Errors: kWrongLength ("HidRecord" for fewer than 8
// bytes; "HidRecord.length" when the length is not the type's; a report that
// is not 64 or 1024 bytes is "HidReport.length"); kUnknownOpcode
// ("HidRecord.type"); kBadMagic ("HidRecord.reserved", any reserved byte not
// zero); kFieldOutOfRange ("HidConfig.speed", "HidConfig.report_bytes",
// "HidLink.status", "HidLink.speed", "HidLink.report_bytes"); kInconsistent
// ("HidConfig.report_bytes": 1024 at full speed; "HidLink.speed": a kUp link
// without config, or speed and size not both zero or both valid;
// "HidLink.interval_us": interval 0 with a config or non-zero without one).
// A report record is decoded without looking at its Report ID: the ends check
// ids themselves, as a real link carries any bytes.
Result<HidRecord> decode_hid_record(ByteSpan bytes) noexcept;

// Encoders write into `out` and return the record length. Errors:
// kWrongLength ("HidRecord.buffer") when `out` is too small; the field errors
// of the decoder for values it would refuse. They never allocate.
Result<std::size_t> encode_hid_config(MutableByteSpan out, const HidConfig& config) noexcept;
Result<std::size_t> encode_hid_report(MutableByteSpan out, std::uint32_t generation,
                                      ByteSpan report) noexcept;
Result<std::size_t> encode_hid_link(MutableByteSpan out, std::uint32_t generation,
                                    const HidLink& link) noexcept;
// kCollected, kRead or kWake. Errors: also kUnknownOpcode for another type.
Result<std::size_t> encode_hid_signal(MutableByteSpan out, HidRecordType type,
                                      std::uint32_t generation) noexcept;

}  // namespace emask::protocol::sim
