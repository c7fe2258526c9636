#include "cli/device_json.hpp"

#include <cstdio>
#include <ctime>

namespace emask::host::cli {

namespace ph = protocol::hid;

nlohmann::json device_entry_json(const device::DeviceEntry& entry) {
    return {{"url", entry.url},
            {"transport", entry.transport},
            {"serial", entry.serial},
            {"product", entry.product},
            {"path", entry.path}};
}

std::vector<std::string> fault_list(std::uint32_t fault_bits) {
    std::vector<std::string> names;
    for (unsigned bit = 0; bit < 32; ++bit) {
        if ((fault_bits & (1U << bit)) == 0) continue;
        const char* name = ph::fault_bit_name(bit);
        names.emplace_back(name != nullptr ? std::string(name) : "bit" + std::to_string(bit));
    }
    return names;
}

nlohmann::json status_json(const ph::Status& status, const std::optional<ph::InfoReply>& info) {
    nlohmann::json j = {{"state", ph::to_string(status.state)},
                        {"progress_permille", status.progress_permille},
                        {"fault_bits", status.fault_bits},
                        {"faults", fault_list(status.fault_bits)},
                        {"session_id", status.session_id},
                        {"frame_count", status.frame_count},
                        {"dropped_frame_count", status.dropped_frame_count},
                        {"undelivered_report_count", status.undelivered_report_count},
                        {"timestamp_us", status.timestamp_us},
                        {"firmware_version", nullptr},
                        {"board", nullptr},
                        {"report_size", nullptr},
                        {"protocol_version", nullptr}};
    if (info) {
        j["firmware_version"] = std::string(info->firmware_version.view());
        j["board"] = std::string(info->board_name.view());
        j["report_size"] = ph::report_bytes(info->report_size);
        j["protocol_version"] = info->protocol_version;
    }
    return j;
}

const char* kind_name(ph::SessionKind kind) noexcept {
    return kind == ph::SessionKind::kTrack ? "track" : "scan";
}

std::string iso8601_utc(std::uint64_t unix_us) {
    const auto seconds = static_cast<std::time_t>(unix_us / 1'000'000U);
    std::tm utc{};
    if (gmtime_r(&seconds, &utc) == nullptr) return "?";
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &utc);
    return buf;
}

nlohmann::json session_json(const ph::SessionEntry& session) {
    return {{"session_id", session.session_id},
            {"kind", kind_name(session.kind)},
            {"complete", session.complete},
            {"created_unix_us", session.created_unix_us},
            {"created", iso8601_utc(session.created_unix_us)},
            {"total_bytes", session.total_bytes},
            {"file_count", session.file_count}};
}

nlohmann::json pull_result_json(const device::PullResult& result) {
    nlohmann::json files = nlohmann::json::array();
    for (const device::PulledFile& f : result.files)
        files.push_back({{"name", f.name},
                         {"bytes", f.bytes},
                         {"crc32", f.crc32},
                         {"fetched", f.fetched},
                         {"resumed_from", f.resumed_from}});
    return {{"session_id", result.session_id},
            {"dir", result.dir},
            {"complete", result.complete},
            {"kind", result.kind},
            {"incomplete_reason", result.incomplete_reason},
            {"files", files}};
}

std::string session_dir_name(std::uint32_t session_id) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "%010u", static_cast<unsigned>(session_id));
    return buf;
}

std::string status_line(const ph::Status& status) {
    std::string faults;
    for (const std::string& name : fault_list(status.fault_bits))
        faults += (faults.empty() ? "" : ",") + name;
    char buf[256];
    std::snprintf(buf, sizeof buf, "%s progress=%u‰ faults=%s session=%u frames=%u dropped=%u undelivered=%u",
                  ph::to_string(status.state), static_cast<unsigned>(status.progress_permille),
                  faults.empty() ? "none" : faults.c_str(), static_cast<unsigned>(status.session_id),
                  static_cast<unsigned>(status.frame_count),
                  static_cast<unsigned>(status.dropped_frame_count),
                  static_cast<unsigned>(status.undelivered_report_count));
    return buf;
}

}  // namespace emask::host::cli
