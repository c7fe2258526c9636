#include "emask/protocol/sim/hid_wire.hpp"

namespace emask::protocol::sim {
namespace {

namespace hid = emask::protocol::hid;

bool valid_speed_and_size(std::uint8_t speed, std::uint16_t bytes) noexcept {
    if (speed != static_cast<std::uint8_t>(HidSpeed::kFull) &&
        speed != static_cast<std::uint8_t>(HidSpeed::kHigh))
        return false;
    const auto size = hid::report_size_for_length(bytes);
    if (!size) return false;
    return !(speed == static_cast<std::uint8_t>(HidSpeed::kFull) && *size == hid::ReportSize::kHighSpeed);
}

void write_header(std::uint8_t* p, HidRecordType type, std::uint32_t generation) noexcept {
    p[0] = static_cast<std::uint8_t>(type);
    p[1] = 0;
    p[2] = 0;
    p[3] = 0;
    store_le<std::uint32_t>(p + 4, generation);
}

std::size_t expected_length(HidRecordType type) noexcept {
    switch (type) {
        case HidRecordType::kConfig: return kHidConfigBytes;
        case HidRecordType::kLink: return kHidLinkBytes;
        case HidRecordType::kCollected:
        case HidRecordType::kRead:
        case HidRecordType::kWake: return kHidSignalBytes;
        case HidRecordType::kReport: return 0;  // variable
    }
    return 0;
}

Result<HidConfig> check_config(const HidConfig& config) noexcept {
    if (config.speed != HidSpeed::kFull && config.speed != HidSpeed::kHigh)
        return fail(ErrorCode::kFieldOutOfRange, "HidConfig.speed", 8);
    if (!hid::report_size_for_length(hid::report_bytes(config.report_size)))
        return fail(ErrorCode::kFieldOutOfRange, "HidConfig.report_bytes", 10);
    if (config.speed == HidSpeed::kFull && config.report_size == hid::ReportSize::kHighSpeed)
        return fail(ErrorCode::kInconsistent, "HidConfig.report_bytes", 10);
    return config;
}

}  // namespace

const char* to_string(HidRecordType type) noexcept {
    switch (type) {
        case HidRecordType::kConfig: return "config";
        case HidRecordType::kReport: return "report";
        case HidRecordType::kCollected: return "collected";
        case HidRecordType::kRead: return "read";
        case HidRecordType::kLink: return "link";
        case HidRecordType::kWake: return "wake";
    }
    return "unknown";
}

const char* to_string(HidSpeed speed) noexcept {
    switch (speed) {
        case HidSpeed::kFull: return "full";
        case HidSpeed::kHigh: return "high";
    }
    return "unknown";
}

const char* to_string(HidLinkStatus status) noexcept {
    switch (status) {
        case HidLinkStatus::kNoPeer: return "no-peer";
        case HidLinkStatus::kUp: return "up";
        case HidLinkStatus::kUnplugged: return "unplugged";
    }
    return "unknown";
}

Result<HidRecord> decode_hid_record(ByteSpan bytes) noexcept {
    if (bytes.size() < kHidRecordHeaderBytes) return fail(ErrorCode::kWrongLength, "HidRecord", bytes.size());
    const std::uint8_t t = bytes[0];
    if (t < static_cast<std::uint8_t>(HidRecordType::kConfig) ||
        t > static_cast<std::uint8_t>(HidRecordType::kWake))
        return fail(ErrorCode::kUnknownOpcode, "HidRecord.type", 0);
    if (bytes[1] != 0 || bytes[2] != 0 || bytes[3] != 0) {
        const std::size_t at = bytes[1] != 0 ? 1 : (bytes[2] != 0 ? 2 : 3);
        return fail(ErrorCode::kBadMagic, "HidRecord.reserved", at);
    }
    HidRecord out;
    out.type = static_cast<HidRecordType>(t);
    out.generation = load_le<std::uint32_t>(bytes.data() + 4);
    if (out.type == HidRecordType::kReport) {
        const ByteSpan report = bytes.subspan(kHidRecordHeaderBytes);
        if (!hid::report_size_for_length(report.size()))
            return fail(ErrorCode::kWrongLength, "HidReport.length", bytes.size());
        out.report = report;
        return out;
    }
    if (bytes.size() != expected_length(out.type))
        return fail(ErrorCode::kWrongLength, "HidRecord.length", bytes.size());
    if (out.type == HidRecordType::kConfig) {
        if (out.generation != 0) return fail(ErrorCode::kBadMagic, "HidConfig.generation", 4);
        if (bytes[9] != 0) return fail(ErrorCode::kBadMagic, "HidRecord.reserved", 9);
        const std::uint8_t speed = bytes[8];
        const std::uint16_t n = load_le<std::uint16_t>(bytes.data() + 10);
        if (speed != static_cast<std::uint8_t>(HidSpeed::kFull) &&
            speed != static_cast<std::uint8_t>(HidSpeed::kHigh))
            return fail(ErrorCode::kFieldOutOfRange, "HidConfig.speed", 8);
        const auto size = hid::report_size_for_length(n);
        if (!size) return fail(ErrorCode::kFieldOutOfRange, "HidConfig.report_bytes", 10);
        out.config = HidConfig{static_cast<HidSpeed>(speed), *size};
        if (!check_config(out.config)) return fail(ErrorCode::kInconsistent, "HidConfig.report_bytes", 10);
        return out;
    }
    if (out.type == HidRecordType::kLink) {
        const std::uint8_t status = bytes[8];
        const std::uint8_t speed = bytes[9];
        const std::uint16_t n = load_le<std::uint16_t>(bytes.data() + 10);
        const std::uint32_t interval_us = load_le<std::uint32_t>(bytes.data() + 12);
        if (status > static_cast<std::uint8_t>(HidLinkStatus::kUnplugged))
            return fail(ErrorCode::kFieldOutOfRange, "HidLink.status", 8);
        out.link.status = static_cast<HidLinkStatus>(status);
        if (speed == 0 && n == 0) {
            if (out.link.status == HidLinkStatus::kUp)
                return fail(ErrorCode::kInconsistent, "HidLink.speed", 9);
            if (interval_us != 0) return fail(ErrorCode::kInconsistent, "HidLink.interval_us", 12);
            return out;
        }
        if (speed > static_cast<std::uint8_t>(HidSpeed::kHigh))
            return fail(ErrorCode::kFieldOutOfRange, "HidLink.speed", 9);
        if (n != 64 && n != 1024) return fail(ErrorCode::kFieldOutOfRange, "HidLink.report_bytes", 10);
        if (!valid_speed_and_size(speed, n)) return fail(ErrorCode::kInconsistent, "HidLink.speed", 9);
        if (interval_us == 0) return fail(ErrorCode::kInconsistent, "HidLink.interval_us", 12);
        out.link.has_config = true;
        out.link.config = HidConfig{static_cast<HidSpeed>(speed), *hid::report_size_for_length(n)};
        out.link.interval_us = interval_us;
        return out;
    }
    return out;  // kCollected, kRead, kWake: the header is all there is
}

Result<std::size_t> encode_hid_config(MutableByteSpan out, const HidConfig& config) noexcept {
    if (auto ok = check_config(config); !ok) return ok.error();
    if (out.size() < kHidConfigBytes) return fail(ErrorCode::kWrongLength, "HidRecord.buffer", out.size());
    write_header(out.data(), HidRecordType::kConfig, 0);
    out[8] = static_cast<std::uint8_t>(config.speed);
    out[9] = 0;
    store_le<std::uint16_t>(out.data() + 10,
                            static_cast<std::uint16_t>(hid::report_bytes(config.report_size)));
    return kHidConfigBytes;
}

Result<std::size_t> encode_hid_report(MutableByteSpan out, std::uint32_t generation,
                                      ByteSpan report) noexcept {
    if (!hid::report_size_for_length(report.size()))
        return fail(ErrorCode::kWrongLength, "HidReport.length", report.size());
    const std::size_t total = kHidRecordHeaderBytes + report.size();
    if (out.size() < total) return fail(ErrorCode::kWrongLength, "HidRecord.buffer", out.size());
    write_header(out.data(), HidRecordType::kReport, generation);
    std::memcpy(out.data() + kHidRecordHeaderBytes, report.data(), report.size());
    return total;
}

Result<std::size_t> encode_hid_link(MutableByteSpan out, std::uint32_t generation,
                                    const HidLink& link) noexcept {
    if (link.status != HidLinkStatus::kNoPeer && link.status != HidLinkStatus::kUp &&
        link.status != HidLinkStatus::kUnplugged)
        return fail(ErrorCode::kFieldOutOfRange, "HidLink.status", 8);
    if (link.has_config) {
        if (auto ok = check_config(link.config); !ok) return fail(ok.error().code, "HidLink.speed", 9);
        if (link.interval_us == 0) return fail(ErrorCode::kInconsistent, "HidLink.interval_us", 12);
    } else {
        if (link.status == HidLinkStatus::kUp) return fail(ErrorCode::kInconsistent, "HidLink.speed", 9);
        if (link.interval_us != 0) return fail(ErrorCode::kInconsistent, "HidLink.interval_us", 12);
    }
    if (out.size() < kHidLinkBytes) return fail(ErrorCode::kWrongLength, "HidRecord.buffer", out.size());
    write_header(out.data(), HidRecordType::kLink, generation);
    out[8] = static_cast<std::uint8_t>(link.status);
    out[9] = link.has_config ? static_cast<std::uint8_t>(link.config.speed) : 0;
    store_le<std::uint16_t>(out.data() + 10, link.has_config ? static_cast<std::uint16_t>(
                                                                   hid::report_bytes(link.config.report_size))
                                                             : std::uint16_t{0});
    store_le<std::uint32_t>(out.data() + 12, link.interval_us);
    return kHidLinkBytes;
}

Result<std::size_t> encode_hid_signal(MutableByteSpan out, HidRecordType type,
                                      std::uint32_t generation) noexcept {
    if (type != HidRecordType::kCollected && type != HidRecordType::kRead && type != HidRecordType::kWake)
        return fail(ErrorCode::kUnknownOpcode, "HidRecord.type", 0);
    if (out.size() < kHidSignalBytes) return fail(ErrorCode::kWrongLength, "HidRecord.buffer", out.size());
    write_header(out.data(), type, generation);
    return kHidSignalBytes;
}

}  // namespace emask::protocol::sim
