#include "manifest.hpp"

#include <algorithm>
#include <cstdio>
#include <limits>

#include "emask/protocol/hid/command.hpp"

namespace emask::firmware::detail {

using nlohmann::json;

const char* kind_name(SessionKind kind) noexcept { return kind == SessionKind::kTrack ? "track" : "scan"; }

namespace {

std::optional<SessionKind> parse_kind(const json& j) {
    if (!j.is_string()) return std::nullopt;
    const auto& s = j.get_ref<const std::string&>();
    if (s == "scan") return SessionKind::kScan;
    if (s == "track") return SessionKind::kTrack;
    return std::nullopt;
}

// Unsigned member `key` of `obj` not above `max`; nullopt if absent or wrong.
std::optional<std::uint64_t> get_uint(const json& obj, const char* key, std::uint64_t max) {
    const auto it = obj.find(key);
    if (it == obj.end() || !it->is_number_unsigned()) return std::nullopt;
    const auto v = it->get<std::uint64_t>();
    if (v > max) return std::nullopt;
    return v;
}

std::string get_string(const json& obj, const char* key) {
    const auto it = obj.find(key);
    return it != obj.end() && it->is_string() ? it->get<std::string>() : std::string{};
}

std::optional<bool> get_bool(const json& obj, const char* key) {
    const auto it = obj.find(key);
    if (it == obj.end() || !it->is_boolean()) return std::nullopt;
    return it->get<bool>();
}

constexpr std::uint64_t kU32 = std::numeric_limits<std::uint32_t>::max();
constexpr std::uint64_t kU64 = std::numeric_limits<std::uint64_t>::max();

}  // namespace

std::string encode_manifest(const SessionInfo& info) {
    json files = json::array();
    for (const auto& f : info.files) {
        files.push_back({{"name", f.name},
                         {"size_bytes", f.size_bytes},
                         {"crc32", f.crc32},
                         {"appendable", f.appendable},
                         {"truncated_bytes", f.truncated_bytes},
                         {"partial", f.partial}});
    }
    json j = {{"format", "emask-session-manifest"},
              {"format_version", kManifestVersion},
              {"session_id", info.id},
              {"kind", kind_name(info.kind)},
              {"state", info.complete ? "complete" : "incomplete"},
              {"created_unix_us", info.created_unix_us},
              {"ended_unix_us", info.ended_unix_us},
              {"incomplete_reason", info.incomplete_reason},
              {"metadata", info.metadata},
              {"files", files}};
    return j.dump(2) + "\n";
}

ManifestOrError decode_manifest(const std::string& text) {
    const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded()) return {std::nullopt, "not valid JSON"};
    if (!j.is_object()) return {std::nullopt, "not a JSON object"};
    if (get_string(j, "format") != "emask-session-manifest")
        return {std::nullopt, "format: not \"emask-session-manifest\""};
    if (get_uint(j, "format_version", kU32) != std::optional<std::uint64_t>(kManifestVersion))
        return {std::nullopt, "format_version: not 1"};
    SessionInfo info;
    const auto id = get_uint(j, "session_id", kU32);
    if (!id || *id == 0) return {std::nullopt, "session_id: not 1..4294967295"};
    info.id = static_cast<SessionId>(*id);
    const auto kind = j.contains("kind") ? parse_kind(j["kind"]) : std::nullopt;
    if (!kind) return {std::nullopt, "kind: not \"scan\" or \"track\""};
    info.kind = *kind;
    const auto state = get_string(j, "state");
    if (state != "complete" && state != "incomplete")
        return {std::nullopt, "state: not \"complete\" or \"incomplete\""};
    info.complete = state == "complete";
    const auto created = get_uint(j, "created_unix_us", kU64);
    const auto ended = get_uint(j, "ended_unix_us", kU64);
    if (!created) return {std::nullopt, "created_unix_us: not an unsigned number"};
    if (!ended) return {std::nullopt, "ended_unix_us: not an unsigned number"};
    info.created_unix_us = *created;
    info.ended_unix_us = *ended;
    const auto reason = j.find("incomplete_reason");
    if (reason == j.end() || !reason->is_string()) return {std::nullopt, "incomplete_reason: not a string"};
    info.incomplete_reason = reason->get<std::string>();
    const auto meta = j.find("metadata");
    if (meta == j.end() || !meta->is_object()) return {std::nullopt, "metadata: not an object"};
    info.metadata = *meta;
    const auto files = j.find("files");
    if (files == j.end() || !files->is_array()) return {std::nullopt, "files: not an array"};
    for (std::size_t i = 0; i < files->size(); ++i) {
        const json& f = (*files)[i];
        const std::string where = "files[" + std::to_string(i) + "]";
        if (!f.is_object()) return {std::nullopt, where + ": not an object"};
        StoredFile sf;
        const auto name = f.find("name");
        if (name == f.end() || !name->is_string() ||
            !protocol::hid::is_valid_blob_name(name->get<std::string>()))
            return {std::nullopt, where + ".name: not a valid blob name"};
        sf.name = name->get<std::string>();
        const auto size = get_uint(f, "size_bytes", kU32);
        const auto crc = get_uint(f, "crc32", kU32);
        const auto appendable = get_bool(f, "appendable");
        const auto truncated = get_uint(f, "truncated_bytes", kU64);
        const auto partial = get_bool(f, "partial");
        if (!size) return {std::nullopt, where + ".size_bytes: not 0..4294967295"};
        if (!crc) return {std::nullopt, where + ".crc32: not an unsigned 32-bit number"};
        if (!appendable) return {std::nullopt, where + ".appendable: not a boolean"};
        if (!truncated) return {std::nullopt, where + ".truncated_bytes: not an unsigned number"};
        if (!partial) return {std::nullopt, where + ".partial: not a boolean"};
        sf.size_bytes = *size;
        sf.crc32 = static_cast<std::uint32_t>(*crc);
        sf.appendable = *appendable;
        sf.truncated_bytes = *truncated;
        sf.partial = *partial;
        if (info.find(sf.name) != nullptr) return {std::nullopt, where + ".name: listed twice"};
        info.files.push_back(std::move(sf));
    }
    std::sort(info.files.begin(), info.files.end(),
              [](const StoredFile& a, const StoredFile& b) { return a.name < b.name; });
    return {std::move(info), {}};
}

std::string encode_header(const SessionHeader& h) {
    const json j = {{"format", "emask-session-header"}, {"session_id", h.id},
                    {"kind", kind_name(h.kind)},        {"created_unix_us", h.created_unix_us},
                    {"metadata", h.metadata},           {"appendable", h.appendable}};
    return j.dump() + "\n";
}

std::optional<SessionHeader> decode_header(const std::string& text) {
    const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (!j.is_object() || get_string(j, "format") != "emask-session-header") return std::nullopt;
    SessionHeader h;
    const auto id = get_uint(j, "session_id", kU32);
    const auto created = get_uint(j, "created_unix_us", kU64);
    const auto kind = j.contains("kind") ? parse_kind(j["kind"]) : std::nullopt;
    const auto meta = j.find("metadata");
    const auto app = j.find("appendable");
    if (!id || *id == 0 || !created || !kind || meta == j.end() || !meta->is_object() || app == j.end() ||
        !app->is_array())
        return std::nullopt;
    h.id = static_cast<SessionId>(*id);
    h.created_unix_us = *created;
    h.kind = *kind;
    h.metadata = *meta;
    for (const auto& a : *app) {
        if (!a.is_string()) return std::nullopt;
        h.appendable.push_back(a.get<std::string>());
    }
    return h;
}

std::string session_dir_name(SessionId id) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "%010u", static_cast<unsigned>(id));
    return buf;
}

SessionId parse_session_dir_name(const std::string& name) noexcept {
    if (name.size() != 10) return 0;
    std::uint64_t v = 0;
    for (const char c : name) {
        if (c < '0' || c > '9') return 0;
        v = v * 10 + static_cast<std::uint64_t>(c - '0');
    }
    return v <= kU32 ? static_cast<SessionId>(v) : 0;
}

}  // namespace emask::firmware::detail
