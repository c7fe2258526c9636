// manifest.json and .session.json codecs (docs/firmware-store.md, "Manifest").
// Decoders never throw: a manifest damaged by tampering or a failing card is
// reported as text and the session is rebuilt as incomplete.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "emask/firmware/session_store.hpp"

namespace emask::firmware::detail {

inline constexpr const char* kManifestName = "manifest.json";
inline constexpr const char* kManifestTmp = ".manifest.json.tmp";
inline constexpr const char* kHeaderName = ".session.json";
inline constexpr const char* kHeaderTmp = ".session.json.tmp";
inline constexpr int kManifestVersion = 1;

std::string encode_manifest(const SessionInfo& info);

struct ManifestOrError {
    std::optional<SessionInfo> info;
    std::string error;  // why it was refused, e.g. "files[2].crc32: not an unsigned 32-bit number"
};
ManifestOrError decode_manifest(const std::string& text);

// What begin_session() knows about an in-progress session: enough for
// recovery to rebuild its manifest after a crash.
struct SessionHeader {
    SessionId id = 0;
    SessionKind kind = SessionKind::kScan;
    std::uint64_t created_unix_us = 0;
    nlohmann::json metadata = nlohmann::json::object();
    std::vector<std::string> appendable;  // files created by append()
};
std::string encode_header(const SessionHeader& header);
std::optional<SessionHeader> decode_header(const std::string& text);

const char* kind_name(SessionKind kind) noexcept;

// "0000000042": fixed width so that directory listings sort by id.
std::string session_dir_name(SessionId id);
// 0 if `name` is not exactly ten digits naming 1..2^32-1.
SessionId parse_session_dir_name(const std::string& name) noexcept;

}  // namespace emask::firmware::detail
