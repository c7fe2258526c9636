#include "emask/protocol/hid/random_messages.hpp"

#include <algorithm>
#include <limits>
#include <string>

namespace emask::protocol::hid {
namespace {

constexpr std::uint64_t kU16Max = std::numeric_limits<std::uint16_t>::max();
constexpr std::uint64_t kU32Max = std::numeric_limits<std::uint32_t>::max();
constexpr std::uint64_t kU64Max = std::numeric_limits<std::uint64_t>::max();

constexpr std::string_view kBlobNameChars =
    "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789._-";

}  // namespace

std::uint64_t RandomMessages::uniform(std::uint64_t lo, std::uint64_t hi) {
    const std::uint64_t raw = (static_cast<std::uint64_t>(rng_()) << 32) | rng_();
    const std::uint64_t span = hi - lo;
    if (span == kU64Max) return raw;
    return lo + raw % (span + 1);  // the modulo bias is irrelevant for tests
}

std::uint64_t RandomMessages::edgy(std::uint64_t lo, std::uint64_t hi) {
    switch (rng_() % 8) {
        case 0: return lo;
        case 1: return hi;
        default: return uniform(lo, hi);
    }
}

std::int32_t RandomMessages::coordinate() {
    const auto span = static_cast<std::uint64_t>(std::int64_t{kCoordMaxQ10} - kCoordMinQ10);
    return static_cast<std::int32_t>(kCoordMinQ10 + static_cast<std::int64_t>(edgy(0, span)));
}

SpotRecord RandomMessages::spot_record() {
    SpotRecord s;
    s.id = static_cast<std::uint16_t>(edgy(0, kU16Max));
    s.state = static_cast<SpotState>(uniform(0, 3));
    s.merged = uniform(0, 1) != 0;
    s.near_edge = uniform(0, 1) != 0;
    s.rms_radius_q4_px = static_cast<std::uint8_t>(edgy(0, 255));
    s.x_q10_px = coordinate();
    s.y_q10_px = coordinate();
    s.intensity_dn = static_cast<std::uint32_t>(edgy(0, kU32Max));
    return s;
}

CentroidFrame RandomMessages::centroid_frame(ReportSize size) {
    const std::size_t cap = spots_per_report(size);
    std::size_t total = 0;
    switch (uniform(0, 2)) {
        case 0: total = edgy(0, cap); break;
        case 1: total = edgy(0, 3 * cap); break;
        default: total = edgy(0, max_spots_per_frame(size)); break;
    }
    CentroidFrame f;
    f.frame.frame_seq = static_cast<std::uint32_t>(edgy(0, kU32Max));
    f.frame.timestamp_us = edgy(0, kU64Max);
    f.frame.exposure_us = static_cast<std::uint32_t>(edgy(0, kU32Max));
    f.frame.width_px = static_cast<std::uint16_t>(edgy(0, kU16Max));
    f.frame.height_px = static_cast<std::uint16_t>(edgy(0, kU16Max));
    f.total_spots = static_cast<std::uint16_t>(total);
    f.part_count = static_cast<std::uint8_t>(reports_per_frame(total, size));
    f.part_index = static_cast<std::uint8_t>(edgy(0, f.part_count - 1U));
    f.spot_count = static_cast<std::uint8_t>(spots_in_part(total, f.part_index, size));
    for (std::size_t i = 0; i < f.spot_count; ++i) f.spots[i] = spot_record();
    return f;
}

Status RandomMessages::status() {
    Status s;
    s.state = static_cast<DaemonState>(edgy(0, kMaxDaemonState));
    s.progress_permille = static_cast<std::uint16_t>(edgy(0, 1000));
    s.fault_bits = static_cast<std::uint32_t>(edgy(0, fault::kAll));
    s.timestamp_us = edgy(0, kU64Max);
    s.session_id = static_cast<std::uint32_t>(edgy(0, kU32Max));
    s.frame_count = static_cast<std::uint32_t>(edgy(0, kU32Max));
    s.dropped_frame_count = static_cast<std::uint32_t>(edgy(0, kU32Max));
    s.undelivered_report_count = static_cast<std::uint32_t>(edgy(0, kU32Max));
    return s;
}

Reply RandomMessages::reply(ReportSize size) {
    Reply r;
    r.request_id = static_cast<std::uint16_t>(edgy(0, kU16Max));
    r.result = static_cast<ResultCode>(edgy(0, kMaxResultCode));
    const bool echo_any = r.result == ResultCode::kUnknownOpcode || r.result == ResultCode::kMalformed;
    r.opcode = static_cast<Opcode>(echo_any ? edgy(0, 255) : edgy(kFirstOpcode, kLastOpcode));
    r.part_count = static_cast<std::uint8_t>(edgy(1, 255));
    r.part_index = static_cast<std::uint8_t>(edgy(0, r.part_count - 1U));
    r.payload_length = static_cast<std::uint16_t>(edgy(0, reply_payload_capacity(size)));
    for (std::size_t i = 0; i < r.payload_length; ++i)
        r.payload[i] = static_cast<std::uint8_t>(uniform(0, 255));
    return r;
}

BlobChunk RandomMessages::blob_chunk(ReportSize size) {
    BlobChunk c;
    c.blob_id = static_cast<std::uint16_t>(edgy(0, kU16Max));
    c.length = static_cast<std::uint16_t>(edgy(0, blob_data_capacity(size)));
    c.offset = static_cast<std::uint32_t>(edgy(0, (kU32Max + 1) - c.length));
    for (std::size_t i = 0; i < c.length; ++i) c.data[i] = static_cast<std::uint8_t>(uniform(0, 255));
    return c;
}

Command RandomMessages::command(ReportSize size) {
    return command(size, static_cast<Opcode>(uniform(kFirstOpcode, kLastOpcode)));
}

Command RandomMessages::command(ReportSize size, Opcode opcode) {
    Command c;
    c.request_id = static_cast<std::uint16_t>(edgy(0, kU16Max));
    switch (opcode) {
        case Opcode::kGetInfo: c.args = GetInfo{}; break;
        case Opcode::kGetStatus: c.args = GetStatus{}; break;
        case Opcode::kStop: c.args = Stop{}; break;
        case Opcode::kStartScan: {
            StartScan a;
            a.columns = static_cast<std::uint16_t>(edgy(1, kU16Max));
            a.spin_speed_mdeg_per_s = static_cast<std::uint32_t>(edgy(1, kU32Max));
            a.options = static_cast<std::uint16_t>(edgy(0, scan_option::kAll));
            c.args = a;
            break;
        }
        case Opcode::kStartTracking: {
            StartTracking a;
            a.frame_rate_hz = static_cast<std::uint16_t>(edgy(1, kU16Max));
            a.exposure_us = static_cast<std::uint32_t>(edgy(1, kU32Max));
            a.spot_size_q4_px = static_cast<std::uint16_t>(edgy(1, kU16Max));
            a.seed_mode = static_cast<SeedMode>(uniform(0, 1));
            a.max_spots = static_cast<std::uint16_t>(edgy(1, kU16Max));
            c.args = a;
            break;
        }
        case Opcode::kSetSpots: {
            SetSpots a;
            if (uniform(0, 15) != 0) {
                a.total = static_cast<std::uint16_t>(edgy(1, kU16Max));
                const std::size_t cap = std::min<std::size_t>(seeds_per_command(size), a.total);
                a.count = static_cast<std::uint8_t>(edgy(1, cap));
                a.first_index = static_cast<std::uint16_t>(edgy(0, a.total - a.count));
                for (std::size_t i = 0; i < a.count; ++i) {
                    a.seeds[i] =
                        SeedSpot{static_cast<std::uint16_t>(edgy(0, kU16Max)), coordinate(), coordinate()};
                }
            }
            c.args = a;
            break;
        }
        case Opcode::kSetLight: {
            SetLight a;
            a.channel = static_cast<LightChannel>(uniform(0, 2));
            a.enable = uniform(0, 1) != 0;
            a.intensity_permille = static_cast<std::uint16_t>(edgy(0, 1000));
            a.strobe_mode = static_cast<StrobeMode>(uniform(0, 2));
            a.strobe_width_us =
                a.strobe_mode == StrobeMode::kStrobe ? static_cast<std::uint32_t>(edgy(1, kU32Max)) : 0;
            c.args = a;
            break;
        }
        case Opcode::kListSessions:
            c.args = ListSessions{static_cast<std::uint16_t>(edgy(0, kU16Max))};
            break;
        case Opcode::kFetchBlob: {
            FetchBlob a;
            a.session_id = static_cast<std::uint32_t>(edgy(1, kU32Max));
            a.offset = static_cast<std::uint32_t>(edgy(0, kU32Max));
            std::string name(edgy(1, kMaxBlobNameChars), 'x');
            for (char& ch : name) ch = kBlobNameChars[uniform(0, kBlobNameChars.size() - 1)];
            if (name.front() == '.') name.front() = '_';
            a.name = *BlobName::from(name);
            c.args = a;
            break;
        }
        case Opcode::kDeleteSession:
            c.args = DeleteSession{static_cast<std::uint32_t>(edgy(1, kU32Max))};
            break;
        case Opcode::kClearFault:
            c.args = ClearFault{static_cast<std::uint32_t>(edgy(0, fault::kAll))};
            break;
    }
    return c;
}

InfoReply RandomMessages::info_reply() {
    auto text = [this] {
        std::string s(edgy(0, kInfoTextChars), ' ');
        for (char& ch : s) ch = static_cast<char>(uniform(0x20, 0x7E));
        return *InfoText::from(s);
    };
    InfoReply info;
    info.protocol_version = static_cast<std::uint16_t>(edgy(0, kU16Max));
    info.report_size = kReportSizes[uniform(0, kReportSizes.size() - 1)];
    info.capabilities = static_cast<std::uint32_t>(edgy(0, capability::kAll));
    info.max_spots = static_cast<std::uint16_t>(edgy(0, kU16Max));
    info.firmware_version = text();
    info.board_name = text();
    return info;
}

SessionList RandomMessages::session_list(ReportSize size) {
    SessionList list;
    list.count = static_cast<std::uint8_t>(edgy(0, session_entries_per_reply(size)));
    list.total_sessions = static_cast<std::uint16_t>(edgy(list.count, kU16Max));
    list.start_index = static_cast<std::uint16_t>(edgy(0, list.total_sessions - list.count));
    for (std::size_t i = 0; i < list.count; ++i) {
        SessionEntry& e = list.entries[i];
        e.session_id = static_cast<std::uint32_t>(edgy(1, kU32Max));
        e.kind = static_cast<SessionKind>(uniform(0, 1));
        e.complete = uniform(0, 1) != 0;
        e.created_unix_us = edgy(0, kU64Max);
        e.total_bytes = static_cast<std::uint32_t>(edgy(0, kU32Max));
        e.file_count = static_cast<std::uint16_t>(edgy(0, kU16Max));
    }
    return list;
}

FetchBlobReply RandomMessages::fetch_blob_reply() {
    return FetchBlobReply{static_cast<std::uint16_t>(edgy(0, kU16Max)),
                          static_cast<std::uint32_t>(edgy(0, kU32Max)),
                          static_cast<std::uint32_t>(edgy(0, kU32Max))};
}

}  // namespace emask::protocol::hid
