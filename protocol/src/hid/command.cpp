#include "emask/protocol/hid/command.hpp"

#include <algorithm>
#include <optional>
#include <utility>

#include "emask/protocol/hid/status.hpp"
#include "wire.hpp"

namespace emask::protocol::hid {
namespace {

using detail::get;
using detail::put;

// Common header (docs/protocol.md §1.8).
constexpr std::size_t kRequestId = 1;
constexpr std::size_t kOpcodeAt = 3;
constexpr std::size_t kArgs = 4;
static_assert(kArgs == kCommandHeaderBytes);

// Variant alternative i must carry opcode i + 1, so that decode can index by
// opcode and opcode_of() needs no table.
template <std::size_t... I>
constexpr bool alternatives_match_opcodes(std::index_sequence<I...>) {
    return ((static_cast<std::size_t>(std::variant_alternative_t<I, CommandArgs>::kOpcode) == I + 1) && ...);
}
static_assert(alternatives_match_opcodes(std::make_index_sequence<std::variant_size_v<CommandArgs>>{}));
static_assert(std::variant_size_v<CommandArgs> == kLastOpcode);

using Check = std::optional<DecodeError>;

// --- argument checks shared by decoder and encoder --------------------------

// start-scan: columns u16 @4, spin_speed_mdeg_per_s u32 @6, options u16 @10.
constexpr std::size_t kScanColumns = 4, kScanSpeed = 6, kScanOptions = 10, kScanEnd = 12;

Check check(const StartScan& a, ReportSize) {
    if (a.columns == 0) return fail(ErrorCode::kFieldOutOfRange, "StartScan.columns", kScanColumns);
    if (a.spin_speed_mdeg_per_s == 0) {
        return fail(ErrorCode::kFieldOutOfRange, "StartScan.spin_speed_mdeg_per_s", kScanSpeed);
    }
    if (a.options & ~scan_option::kAll) return fail(ErrorCode::kBadMagic, "StartScan.options", kScanOptions);
    return std::nullopt;
}

// start-tracking: frame_rate_hz u16 @4, exposure_us u32 @6, spot_size_q4_px u16
// @10, seed_mode u8 @12, max_spots u16 @13.
constexpr std::size_t kTrackRate = 4, kTrackExposure = 6, kTrackSpotSize = 10, kTrackSeedMode = 12,
                      kTrackMaxSpots = 13, kTrackEnd = 15;

Check check(const StartTracking& a, ReportSize) {
    if (a.frame_rate_hz == 0)
        return fail(ErrorCode::kFieldOutOfRange, "StartTracking.frame_rate_hz", kTrackRate);
    if (a.exposure_us == 0)
        return fail(ErrorCode::kFieldOutOfRange, "StartTracking.exposure_us", kTrackExposure);
    if (a.spot_size_q4_px == 0) {
        return fail(ErrorCode::kFieldOutOfRange, "StartTracking.spot_size_q4_px", kTrackSpotSize);
    }
    if (static_cast<std::uint8_t>(a.seed_mode) > static_cast<std::uint8_t>(SeedMode::kListed)) {
        return fail(ErrorCode::kFieldOutOfRange, "StartTracking.seed_mode", kTrackSeedMode);
    }
    if (a.max_spots == 0) return fail(ErrorCode::kFieldOutOfRange, "StartTracking.max_spots", kTrackMaxSpots);
    return std::nullopt;
}

// set-spots: first_index u16 @4, total u16 @6, count u8 @8, then count
// records of 8 bytes: id u16 @+0, x i24 @+2, y i24 @+5.
constexpr std::size_t kSpotsFirst = 4, kSpotsTotal = 6, kSpotsCount = 8, kSpotsRecords = 9;
constexpr std::size_t kSeedId = 0, kSeedX = 2, kSeedY = 5;
static_assert(kSpotsRecords == kSetSpotsHeaderBytes && kSeedY + 3 == kSeedRecordBytes);

constexpr std::size_t seed_offset(std::size_t i) { return kSpotsRecords + i * kSeedRecordBytes; }

Check check(const SetSpots& a, ReportSize size) {
    if (a.count > seeds_per_command(size))
        return fail(ErrorCode::kInconsistent, "SetSpots.count", kSpotsCount);
    if (a.total == 0) {
        if (a.first_index != 0) return fail(ErrorCode::kInconsistent, "SetSpots.first_index", kSpotsFirst);
        if (a.count != 0) return fail(ErrorCode::kInconsistent, "SetSpots.count", kSpotsCount);
        return std::nullopt;
    }
    if (a.count == 0) return fail(ErrorCode::kInconsistent, "SetSpots.count", kSpotsCount);
    if (std::size_t{a.first_index} + a.count > a.total) {
        return fail(ErrorCode::kInconsistent, "SetSpots.first_index", kSpotsFirst);
    }
    return std::nullopt;
}

// set-light: channel u8 @4, enable u8 @5, intensity_permille u16 @6,
// strobe_mode u8 @8, strobe_width_us u32 @9.
constexpr std::size_t kLightChannel = 4, kLightEnable = 5, kLightIntensity = 6, kLightMode = 8,
                      kLightWidth = 9, kLightEnd = 13;

Check check(const SetLight& a, ReportSize) {
    if (static_cast<std::uint8_t>(a.channel) > static_cast<std::uint8_t>(LightChannel::kLine)) {
        return fail(ErrorCode::kFieldOutOfRange, "SetLight.channel", kLightChannel);
    }
    if (a.intensity_permille > 1000) {
        return fail(ErrorCode::kFieldOutOfRange, "SetLight.intensity_permille", kLightIntensity);
    }
    if (static_cast<std::uint8_t>(a.strobe_mode) > static_cast<std::uint8_t>(StrobeMode::kContinuous)) {
        return fail(ErrorCode::kFieldOutOfRange, "SetLight.strobe_mode", kLightMode);
    }
    if ((a.strobe_mode == StrobeMode::kStrobe) != (a.strobe_width_us != 0)) {
        return fail(ErrorCode::kInconsistent, "SetLight.strobe_width_us", kLightWidth);
    }
    return std::nullopt;
}

// list-sessions: start_index u16 @4.
constexpr std::size_t kListStart = 4, kListEnd = 6;

// fetch-blob: session_id u32 @4, offset u32 @8, name char[32] @12 (NUL-padded).
constexpr std::size_t kFetchSession = 4, kFetchOffset = 8, kFetchName = 12,
                      kFetchEnd = kFetchName + kMaxBlobNameChars;
static_assert(kFetchEnd <= kMaxCommandBytes);

Check check(const FetchBlob& a, ReportSize) {
    if (a.session_id == 0) return fail(ErrorCode::kFieldOutOfRange, "FetchBlob.session_id", kFetchSession);
    if (!is_valid_blob_name(a.name.view()))
        return fail(ErrorCode::kFieldOutOfRange, "FetchBlob.name", kFetchName);
    return std::nullopt;
}

// delete-session: session_id u32 @4.
constexpr std::size_t kDeleteSession = 4, kDeleteEnd = 8;

Check check(const DeleteSession& a, ReportSize) {
    if (a.session_id == 0)
        return fail(ErrorCode::kFieldOutOfRange, "DeleteSession.session_id", kDeleteSession);
    return std::nullopt;
}

// clear-fault: mask u32 @4.
constexpr std::size_t kClearMask = 4, kClearEnd = 8;

Check check(const ClearFault& a, ReportSize) {
    if (a.mask & ~fault::kAll) return fail(ErrorCode::kBadMagic, "ClearFault.mask", kClearMask);
    return std::nullopt;
}

Check check(const GetInfo&, ReportSize) { return std::nullopt; }
Check check(const GetStatus&, ReportSize) { return std::nullopt; }
Check check(const Stop&, ReportSize) { return std::nullopt; }
Check check(const ListSessions&, ReportSize) { return std::nullopt; }

// --- decoding ----------------------------------------------------------------

struct DecodedArgs {
    CommandArgs args;
    std::size_t end;  // first byte after the arguments
};

Result<DecodedArgs> read_args(Opcode opcode, ByteSpan r, ReportSize size) {
    switch (opcode) {
        case Opcode::kGetInfo: return DecodedArgs{GetInfo{}, kArgs};
        case Opcode::kGetStatus: return DecodedArgs{GetStatus{}, kArgs};
        case Opcode::kStop: return DecodedArgs{Stop{}, kArgs};
        case Opcode::kStartScan: {
            StartScan a;
            a.columns = get<std::uint16_t>(r, kScanColumns);
            a.spin_speed_mdeg_per_s = get<std::uint32_t>(r, kScanSpeed);
            a.options = get<std::uint16_t>(r, kScanOptions);
            if (auto e = check(a, size)) return *e;
            return DecodedArgs{a, kScanEnd};
        }
        case Opcode::kStartTracking: {
            StartTracking a;
            a.frame_rate_hz = get<std::uint16_t>(r, kTrackRate);
            a.exposure_us = get<std::uint32_t>(r, kTrackExposure);
            a.spot_size_q4_px = get<std::uint16_t>(r, kTrackSpotSize);
            a.seed_mode = static_cast<SeedMode>(r[kTrackSeedMode]);
            a.max_spots = get<std::uint16_t>(r, kTrackMaxSpots);
            if (auto e = check(a, size)) return *e;
            return DecodedArgs{a, kTrackEnd};
        }
        case Opcode::kSetSpots: {
            SetSpots a;
            a.first_index = get<std::uint16_t>(r, kSpotsFirst);
            a.total = get<std::uint16_t>(r, kSpotsTotal);
            a.count = r[kSpotsCount];
            if (auto e = check(a, size)) return *e;
            // count <= seeds_per_command(size): every record is inside the report.
            for (std::size_t i = 0; i < a.count; ++i) {
                const ByteSpan rec = r.subspan(seed_offset(i), kSeedRecordBytes);
                a.seeds[i].id = get<std::uint16_t>(rec, kSeedId);
                a.seeds[i].x_q10_px = detail::get_i24(rec, kSeedX);
                a.seeds[i].y_q10_px = detail::get_i24(rec, kSeedY);
            }
            return DecodedArgs{a, seed_offset(a.count)};
        }
        case Opcode::kSetLight: {
            if (r[kLightEnable] > 1)
                return fail(ErrorCode::kFieldOutOfRange, "SetLight.enable", kLightEnable);
            SetLight a;
            a.channel = static_cast<LightChannel>(r[kLightChannel]);
            a.enable = r[kLightEnable] != 0;
            a.intensity_permille = get<std::uint16_t>(r, kLightIntensity);
            a.strobe_mode = static_cast<StrobeMode>(r[kLightMode]);
            a.strobe_width_us = get<std::uint32_t>(r, kLightWidth);
            if (auto e = check(a, size)) return *e;
            return DecodedArgs{a, kLightEnd};
        }
        case Opcode::kListSessions: {
            ListSessions a;
            a.start_index = get<std::uint16_t>(r, kListStart);
            return DecodedArgs{a, kListEnd};
        }
        case Opcode::kFetchBlob: {
            FetchBlob a;
            a.session_id = get<std::uint32_t>(r, kFetchSession);
            a.offset = get<std::uint32_t>(r, kFetchOffset);
            const ByteSpan field = r.subspan(kFetchName, kMaxBlobNameChars);
            const auto nul =
                static_cast<std::size_t>(std::find(field.begin(), field.end(), 0) - field.begin());
            const std::size_t pad = detail::first_nonzero(field, nul);
            if (pad != field.size()) return fail(ErrorCode::kBadMagic, "FetchBlob.name", kFetchName + pad);
            const std::string_view text(reinterpret_cast<const char*>(field.data()), nul);
            a.name = *BlobName::from(text);  // nul <= kMaxBlobNameChars
            if (auto e = check(a, size)) return *e;
            return DecodedArgs{a, kFetchEnd};
        }
        case Opcode::kDeleteSession: {
            DeleteSession a;
            a.session_id = get<std::uint32_t>(r, kDeleteSession);
            if (auto e = check(a, size)) return *e;
            return DecodedArgs{a, kDeleteEnd};
        }
        case Opcode::kClearFault: {
            ClearFault a;
            a.mask = get<std::uint32_t>(r, kClearMask);
            if (auto e = check(a, size)) return *e;
            return DecodedArgs{a, kClearEnd};
        }
    }
    return fail(ErrorCode::kUnknownOpcode, "Command.opcode", kOpcodeAt);
}

// --- encoding ------------------------------------------------------------------
// Each returns the first byte after the arguments. The buffer is already
// zero-filled by begin_report().

std::size_t write_args(const GetInfo&, MutableByteSpan) { return kArgs; }
std::size_t write_args(const GetStatus&, MutableByteSpan) { return kArgs; }
std::size_t write_args(const Stop&, MutableByteSpan) { return kArgs; }

std::size_t write_args(const StartScan& a, MutableByteSpan r) {
    put<std::uint16_t>(r, kScanColumns, a.columns);
    put<std::uint32_t>(r, kScanSpeed, a.spin_speed_mdeg_per_s);
    put<std::uint16_t>(r, kScanOptions, a.options);
    return kScanEnd;
}

std::size_t write_args(const StartTracking& a, MutableByteSpan r) {
    put<std::uint16_t>(r, kTrackRate, a.frame_rate_hz);
    put<std::uint32_t>(r, kTrackExposure, a.exposure_us);
    put<std::uint16_t>(r, kTrackSpotSize, a.spot_size_q4_px);
    r[kTrackSeedMode] = static_cast<std::uint8_t>(a.seed_mode);
    put<std::uint16_t>(r, kTrackMaxSpots, a.max_spots);
    return kTrackEnd;
}

std::size_t write_args(const SetSpots& a, MutableByteSpan r) {
    put<std::uint16_t>(r, kSpotsFirst, a.first_index);
    put<std::uint16_t>(r, kSpotsTotal, a.total);
    r[kSpotsCount] = a.count;
    for (std::size_t i = 0; i < a.count; ++i) {
        const MutableByteSpan rec = r.subspan(seed_offset(i), kSeedRecordBytes);
        put<std::uint16_t>(rec, kSeedId, a.seeds[i].id);
        detail::put_i24(rec, kSeedX, a.seeds[i].x_q10_px);
        detail::put_i24(rec, kSeedY, a.seeds[i].y_q10_px);
    }
    return seed_offset(a.count);
}

std::size_t write_args(const SetLight& a, MutableByteSpan r) {
    r[kLightChannel] = static_cast<std::uint8_t>(a.channel);
    r[kLightEnable] = a.enable ? 1 : 0;
    put<std::uint16_t>(r, kLightIntensity, a.intensity_permille);
    r[kLightMode] = static_cast<std::uint8_t>(a.strobe_mode);
    put<std::uint32_t>(r, kLightWidth, a.strobe_width_us);
    return kLightEnd;
}

std::size_t write_args(const ListSessions& a, MutableByteSpan r) {
    put<std::uint16_t>(r, kListStart, a.start_index);
    return kListEnd;
}

std::size_t write_args(const FetchBlob& a, MutableByteSpan r) {
    put<std::uint32_t>(r, kFetchSession, a.session_id);
    put<std::uint32_t>(r, kFetchOffset, a.offset);
    const std::string_view name = a.name.view();
    std::copy(name.begin(), name.end(), r.begin() + kFetchName);
    return kFetchEnd;
}

std::size_t write_args(const DeleteSession& a, MutableByteSpan r) {
    put<std::uint32_t>(r, kDeleteSession, a.session_id);
    return kDeleteEnd;
}

std::size_t write_args(const ClearFault& a, MutableByteSpan r) {
    put<std::uint32_t>(r, kClearMask, a.mask);
    return kClearEnd;
}

// Values a decoder could never produce, beyond check(): coordinates outside
// 24 bits.
Check check_representable(const SetSpots& a) {
    for (std::size_t i = 0; i < a.count; ++i) {
        if (!detail::fits_i24(a.seeds[i].x_q10_px)) {
            return fail(ErrorCode::kFieldOutOfRange, "SeedSpot.x", seed_offset(i) + kSeedX);
        }
        if (!detail::fits_i24(a.seeds[i].y_q10_px)) {
            return fail(ErrorCode::kFieldOutOfRange, "SeedSpot.y", seed_offset(i) + kSeedY);
        }
    }
    return std::nullopt;
}
template <typename Args>
Check check_representable(const Args&) {
    return std::nullopt;
}

}  // namespace

bool is_valid_blob_name(std::string_view name) noexcept {
    if (name.empty() || name.size() > kMaxBlobNameChars || name.front() == '.') return false;
    return std::all_of(name.begin(), name.end(), [](char c) {
        return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '.' ||
               c == '_' || c == '-';
    });
}

bool operator==(const SetSpots& a, const SetSpots& b) noexcept {
    return a.first_index == b.first_index && a.total == b.total && a.count == b.count &&
           std::equal(a.seeds.begin(), a.seeds.begin() + a.count, b.seeds.begin());
}

Opcode opcode_of(const CommandArgs& args) noexcept {
    return std::visit([](const auto& a) { return std::decay_t<decltype(a)>::kOpcode; }, args);
}

Result<Command> decode_command(ByteSpan report) {
    const auto size = detail::check_report(report, ReportId::kCommand, "Command", "Command.report_id");
    if (!size) return size.error();

    const std::uint8_t op = report[kOpcodeAt];
    if (!is_known_opcode(op)) return fail(ErrorCode::kUnknownOpcode, "Command.opcode", kOpcodeAt);
    auto args = read_args(static_cast<Opcode>(op), report, *size);
    if (!args) return args.error();

    const std::size_t pad = detail::first_nonzero(report, args->end);
    if (pad != report.size()) return fail(ErrorCode::kBadMagic, "Command.padding", pad);
    return Command{get<std::uint16_t>(report, kRequestId), std::move(args->args)};
}

Result<std::size_t> encode(const Command& command, MutableByteSpan report) {
    const auto size = detail::begin_report(report, ReportId::kCommand, "Command");
    if (!size) return size.error();

    const Check bad = std::visit(
        [&](const auto& a) -> Check {
            if (auto e = check(a, *size)) return e;
            return check_representable(a);
        },
        command.args);
    if (bad) return *bad;

    put<std::uint16_t>(report, kRequestId, command.request_id);
    report[kOpcodeAt] = static_cast<std::uint8_t>(opcode_of(command.args));
    std::visit([&](const auto& a) { write_args(a, report); }, command.args);
    return report.size();
}

}  // namespace emask::protocol::hid
