// "No recorded data lost", checked on a session the CLI pulled into a
// folder: every file metadata.json's `files` table lists is there with that
// size and CRC-32 (docs/firmware-store.md), no `.partial` is left, and each
// file is byte for byte the device's own blob (fetch-blob, whose transfer
// CRC is the store's manifest entry), so nothing was cut, padded or mixed up
// on the way.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "device/device_client.hpp"
#include "emask/drivers/status.hpp"

namespace emask::e2e {

struct PulledSession {
    bool has_metadata = false;
    nlohmann::json metadata;            // DIR/metadata.json
    std::vector<std::string> files;     // regular files in DIR, sorted
    std::vector<std::string> listed;    // names in metadata.json's files table
    std::vector<std::string> problems;  // one line each: missing, size/CRC disagreement, .partial left

    bool complete() const { return has_metadata && metadata.value("complete", false); }
    std::string incomplete_reason() const {
        return has_metadata ? metadata.value("incomplete_reason", "") : "";
    }
    bool has(const std::string& name) const;
    std::string describe() const;  // the problems, one per line
};

// Reads DIR and checks it against its metadata.json. A folder without
// metadata.json (a session recovered after a crash has none) is checked for
// .partial files only. Errors: kNotFound (no such folder), kProtocol
// (metadata.json that does not parse).
drivers::Expected<PulledSession> check_pulled_session(const std::string& dir);

// Fetches every file of `names` from session `session_id` and compares it
// with DIR/NAME. Returns the problems (empty: all identical).
std::vector<std::string> compare_with_device(host::device::DeviceClient& client, std::uint32_t session_id,
                                             const std::string& dir, const std::vector<std::string>& names);

}  // namespace emask::e2e
