// Internal to session_pull: the files table of a session's metadata.json.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "emask/drivers/status.hpp"

namespace emask::host::device {

struct TableEntry {
    std::string name;
    std::uint64_t size_bytes = 0;
    std::uint32_t crc32 = 0;
};

struct SessionTable {
    std::vector<TableEntry> files;  // sorted by name; never metadata.json itself
    std::string incomplete_reason;  // "" when metadata.json has none
};

// Parses metadata.json. The daemon writes `files` as an object keyed by name,
// {"NAME": {"bytes": N, "crc32": C}}; the store's manifest layout, an array
// [{"name", "size_bytes", "crc32"}], is taken too. Errors: kProtocol naming
// what is wrong (not JSON, no files table, an entry without a valid name,
// size or CRC-32).
drivers::Expected<SessionTable> parse_session_table(std::span<const std::uint8_t> metadata_json);

}  // namespace emask::host::device
